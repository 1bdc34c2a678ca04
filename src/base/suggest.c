/* suggest: nearest-name suggestions for typos (see include/base/suggest.h). */
#include "base/suggest.h"

#include <stdio.h>
#include <string.h>

#define MAXLEN 127

size_t bk_edit_distance(const char *a, const char *b)
{
    size_t na = strlen(a), nb = strlen(b);
    if (na > MAXLEN || nb > MAXLEN) return (size_t)-1;
    /* three rows of the optimal-string-alignment table */
    size_t d0[MAXLEN + 2], d1[MAXLEN + 2], d2[MAXLEN + 2];
    size_t *pp = d0, *p = d1, *c = d2;
    for (size_t j = 0; j <= nb; j++) p[j] = j;
    for (size_t i = 1; i <= na; i++) {
        c[0] = i;
        for (size_t j = 1; j <= nb; j++) {
            size_t cost = a[i - 1] != b[j - 1];
            size_t v = p[j] + 1;
            if (c[j - 1] + 1 < v) v = c[j - 1] + 1;
            if (p[j - 1] + cost < v) v = p[j - 1] + cost;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && pp[j - 2] + 1 < v)
                v = pp[j - 2] + 1;
            c[j] = v;
        }
        size_t *t = pp;
        pp = p;
        p = c;
        c = t;
    }
    return p[nb];
}

const char *bk_suggest(const char *word, const char *const *cands, size_t n)
{
    size_t len = strlen(word), limit = len / 3 > 0 ? len / 3 : 1, best = (size_t)-1;
    const char *pick = NULL;
    for (size_t i = 0; i < n; i++) {
        if (!cands[i]) continue;
        size_t nc = strlen(cands[i]);
        if ((nc > len ? nc - len : len - nc) > limit) continue; /* the distance is at least that */
        size_t d = bk_edit_distance(word, cands[i]);
        if (d > 0 && d <= limit && d < best) {
            best = d;
            pick = cands[i];
        }
    }
    return pick;
}

const char *bk_suggest_phrase(char *buf, size_t len, const char *word, const char *const *cands, size_t n)
{
    const char *s = bk_suggest(word, cands, n);
    if (s) snprintf(buf, len, " (did you mean \"%s\"?)", s);
    else if (len) buf[0] = 0;
    return buf;
}
