/* movie: frames of raw RGB24 piped to ffmpeg (H.264, yuv420p, the frame
 * padded to even size), for `buckle run --movie` and `buckle compare
 * --movie`. ffmpeg is started with posix_spawnp and an argument vector,
 * never through a shell, so a movie name may hold any character (', $,
 * spaces). The movie grows under NAME.tmp.EXT and is renamed when whole;
 * a failed or interrupted one is removed. */
#ifndef BK_APP_MOVIE_H
#define BK_APP_MOVIE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <sys/types.h>

#include "base/error.h"

typedef struct bk_movie {
    FILE *pipe;        /* raw RGB24 frames, in order; NULL when not open */
    pid_t pid;
    char tmp[1100], name[1100];
} bk_movie;

/* Before any work: the movie's folder there and writable, ffmpeg on PATH,
 * and a one-frame trial encode at fps into a file of the movie's extension
 * in its folder (the container must take H.264: .mp4, .mkv and .mov do,
 * .gif and .webm do not). About 0.1 s. 0, or -1 with what is wrong in msg
 * (the caller names its key or flag). */
int bk_movie_check(const char *path, double fps, char *msg, size_t len);

/* Starts ffmpeg for frames of width x height px playing at fps. */
int bk_movie_open(bk_movie *mv, const char *path, int width, int height, double fps, bk_err *err);

/* One frame: 3 * width * height bytes, rows top-down. */
int bk_movie_write_rgb(bk_movie *mv, const uint8_t *rgb, size_t bytes, bk_err *err);

/* Ends the movie: kept (renamed to its name) when ok and ffmpeg succeeded,
 * else removed. Nothing to do when it was never opened. */
int bk_movie_close(bk_movie *mv, int ok, bk_err *err);

#endif
