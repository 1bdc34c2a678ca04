/* movie: ffmpeg started without a shell, fed raw RGB24 frames through a
 * pipe (see include/app/movie.h). */
#include "app/movie.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

/* Starts argv (argv[0] found on PATH) with stdin from fd_in (-1: /dev/null)
 * and stdout/stderr on /dev/null, stderr kept when keep_stderr. 0, or the
 * errno of the failed start (ENOENT: not on PATH). */
static int spawn(char *const argv[], int fd_in, int keep_stderr, pid_t *pid)
{
    posix_spawn_file_actions_t fa;
    if (posix_spawn_file_actions_init(&fa) != 0) return ENOMEM;
    int rc = fd_in >= 0 ? posix_spawn_file_actions_adddup2(&fa, fd_in, 0)
                        : posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    if (rc == 0) rc = posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    if (rc == 0 && !keep_stderr) rc = posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    /* ffmpeg gets SIGPIPE's default back (bk_movie_open ignores it here) */
    posix_spawnattr_t at;
    int have_at = rc == 0 && posix_spawnattr_init(&at) == 0;
    sigset_t def;
    sigemptyset(&def);
    sigaddset(&def, SIGPIPE);
    if (have_at && (posix_spawnattr_setsigdefault(&at, &def) != 0 ||
                    posix_spawnattr_setflags(&at, POSIX_SPAWN_SETSIGDEF) != 0))
        rc = EINVAL;
    if (rc == 0) rc = posix_spawnp(pid, argv[0], &fa, have_at ? &at : NULL, argv, environ);
    if (have_at) posix_spawnattr_destroy(&at);
    posix_spawn_file_actions_destroy(&fa);
    return rc;
}

/* The exit status of pid (-1 when it did not exit normally). */
static int wait_status(pid_t pid)
{
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Where the movie is written while it grows: NAME.tmp.EXT (EXT kept, so
 * that ffmpeg picks the container from it; .mp4 when there is none). */
static void movie_tmp_name(const char *name, char *tmp, size_t len)
{
    const char *slash = strrchr(name, '/'), *dot = strrchr(name, '.');
    if (dot && slash && dot < slash) dot = NULL;
    snprintf(tmp, len, "%.*s.tmp%s", dot ? (int)(dot - name) : (int)strlen(name), name, dot ? dot : ".mp4");
}

/* The ffmpeg arguments of a movie of w x h RGB frames at fps from stdin
 * (input NULL) or from a file, into out; H.264, yuv420p, even frame size. */
static void movie_argv(char *argv[32], char buf[4][64], int w, int h, double fps, const char *input, int frames,
                       const char *out)
{
    size_t k = 0;
    snprintf(buf[0], sizeof buf[0], "%dx%d", w, h);
    snprintf(buf[1], sizeof buf[1], "%.9g", fps);
    snprintf(buf[2], sizeof buf[2], "%d", frames);
    static char *const head[] = {"ffmpeg", "-nostdin", "-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo",
                                 "-pix_fmt", "rgb24", "-s"};
    for (size_t i = 0; i < sizeof head / sizeof head[0]; i++) argv[k++] = head[i];
    argv[k++] = buf[0];
    argv[k++] = "-r";
    argv[k++] = buf[1];
    argv[k++] = "-i";
    argv[k++] = (char *)(input ? input : "-");
    if (frames > 0) { argv[k++] = "-frames:v"; argv[k++] = buf[2]; }
    static char *const tail[] = {"-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p"};
    for (size_t i = 0; i < sizeof tail / sizeof tail[0]; i++) argv[k++] = tail[i];
    argv[k++] = (char *)out;
    argv[k] = NULL;
}

int bk_movie_check(const char *path, double fps, char *msg, size_t len)
{
    char folder[1100] = ".";
    const char *slash = strrchr(path, '/');
    if (!path[0]) return snprintf(msg, len, "the movie has no name"), -1;
    if (slash && !slash[1]) return snprintf(msg, len, "%s: names a folder, not a movie file", path), -1;
    if (slash) snprintf(folder, sizeof folder, "%.*s", slash == path ? 1 : (int)(slash - path), path);
    struct stat sb;
    if (stat(folder, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return snprintf(msg, len, "%s: the folder %s does not exist", path, folder), -1;
    if (access(folder, W_OK) != 0) return snprintf(msg, len, "%s: the folder %s is not writable", path, folder), -1;
    char tmp[1100], *argv[32], buf[4][64];
    movie_tmp_name(path, tmp, sizeof tmp);
    movie_argv(argv, buf, 64, 64, fps > 0 ? fps : 25, "/dev/zero", 1, tmp);
    pid_t pid;
    int started = spawn(argv, -1, 0, &pid);
    if (started != 0)
        return snprintf(msg, len, "%s: ffmpeg was not found (%s; Debian: apt-get install ffmpeg)", path,
                        strerror(started)), -1;
    int st = wait_status(pid);
    remove(tmp);
    if (st != 0) {
        const char *dot = strrchr(tmp, '.');
        return snprintf(msg, len, "%s: ffmpeg cannot write H.264 (libx264) into a %s file (use .mp4, .mkv or .mov)",
                        path, dot ? dot : ""), -1;
    }
    return 0;
}

int bk_movie_open(bk_movie *mv, const char *path, int width, int height, double fps, bk_err *err)
{
    memset(mv, 0, sizeof *mv);
    /* An encoder that dies mid-movie (or quits on the terminal's Ctrl-C)
     * must make the next write fail with EPIPE, reported as an error with
     * whole files, not kill this process with SIGPIPE and a .tmp behind. */
    signal(SIGPIPE, SIG_IGN);
    snprintf(mv->name, sizeof mv->name, "%s", path);
    movie_tmp_name(path, mv->tmp, sizeof mv->tmp);
    char *argv[32], buf[4][64];
    movie_argv(argv, buf, width, height, fps, NULL, 0, mv->tmp);
    int fd[2];
    if (pipe(fd) < 0) return bk_err_io(err, "--movie %s: cannot make a pipe: %s", path, strerror(errno));
    (void)fcntl(fd[1], F_SETFD, FD_CLOEXEC); /* ffmpeg must not hold its own stdin open */
    int rc = spawn(argv, fd[0], 1, &mv->pid);
    close(fd[0]);
    if (rc != 0) {
        close(fd[1]);
        return bk_err_set(err, "--movie %s: cannot start ffmpeg: %s", path, strerror(rc));
    }
    if (!(mv->pipe = fdopen(fd[1], "w"))) {
        close(fd[1]);
        wait_status(mv->pid);
        remove(mv->tmp); /* ffmpeg may have made it before it saw the end of its input */
        return bk_err_nomem(err, "the movie pipe");
    }
    return 0;
}

int bk_movie_write_rgb(bk_movie *mv, const uint8_t *rgb, size_t bytes, bk_err *err)
{
    if (fwrite(rgb, 1, bytes, mv->pipe) != bytes || fflush(mv->pipe) != 0)
        return bk_err_set(err, "movie: writing a frame to the encoder failed: %s", strerror(errno));
    return 0;
}

int bk_movie_close(bk_movie *mv, int ok, bk_err *err)
{
    if (!mv->pipe) return 0;
    fclose(mv->pipe);
    int st = wait_status(mv->pid);
    mv->pipe = NULL;
    if (!ok) { remove(mv->tmp); return 0; }
    if (st != 0) { remove(mv->tmp); return bk_err_set(err, "--movie %s: ffmpeg failed (status %d)", mv->name, st); }
    if (rename(mv->tmp, mv->name) < 0) return bk_err_set(err, "--movie %s: cannot rename the finished movie", mv->name);
    return 0;
}
