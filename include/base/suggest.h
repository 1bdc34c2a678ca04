/* suggest: "did you mean ...?" for a misspelt command, preset, key or flag.
 * Damerau-Levenshtein distance (adjacent swaps count one), so "fsp" finds
 * "fps" and "--camear" finds "--camera". */
#ifndef BK_BASE_SUGGEST_H
#define BK_BASE_SUGGEST_H

#include <stddef.h>

/* Edit distance between a and b (each at most 127 characters; longer ones
 * compare as far apart). */
size_t bk_edit_distance(const char *a, const char *b);

/* The candidate nearest to word, if it is near enough to be a typo (at most
 * a third of the word's length away, and at least one edit), else NULL.
 * cands has n entries; NULL entries are skipped. */
const char *bk_suggest(const char *word, const char *const *cands, size_t n);

/* Formats " (did you mean \"X\"?)" into buf when there is a suggestion,
 * else an empty string; returns buf, for use inside messages. */
const char *bk_suggest_phrase(char *buf, size_t len, const char *word, const char *const *cands, size_t n);

#endif
