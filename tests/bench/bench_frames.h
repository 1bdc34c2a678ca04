/* bench_frames: the frames pipeline benchmark (make bench). */
#ifndef BK_BENCH_FRAMES_H
#define BK_BENCH_FRAMES_H

int bench_frames_run(void);

#endif
