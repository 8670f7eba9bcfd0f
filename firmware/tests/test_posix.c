/*
 * test_posix.c - the built humanoid_posix program as a separate process: the listening line,
 * HELLO over a real TCP socket, real-time ticking, reconnecting after a client leaves, the
 * pseudo-terminal mode, argument errors (a port outside 0..65535), the warning about a
 * non-loopback address, and a clean exit on SIGTERM.
 * argv[1] is the executable, argv[2] a scratch directory (the working directory of the child).
 * Every wait has a deadline; nothing sleeps and hopes.
 */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "frame.h"
#include "wire.h"

#define DEADLINE_MS 5000

static const char *exe;
static const char *scratch;

typedef struct {
    pid_t pid;
    int out_fd;
    int err_fd;
    char line[256];
    char err[1024]; /* what the child wrote to stderr, filled by stop() */
} child_t;

static int64_t now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Start the program with args; read its first stdout line (with a deadline). */
static void spawn(child_t *c, const char *a1, const char *a2)
{
    int pipefd[2];
    int errfd[2];
    size_t len = 0;
    int64_t deadline = now_ms() + DEADLINE_MS;
    assert_int_equal(pipe(pipefd), 0);
    assert_int_equal(pipe(errfd), 0);
    c->pid = fork();
    assert_true(c->pid >= 0);
    if (c->pid == 0) {
        dup2(pipefd[1], STDOUT_FILENO);
        dup2(errfd[1], STDERR_FILENO);
        close(pipefd[0]);
        close(pipefd[1]);
        close(errfd[0]);
        close(errfd[1]);
        if (chdir(scratch) != 0) {
            _exit(127);
        }
        execl(exe, exe, a1, a2, "--storage", "test_posix_params.bin", (char *)NULL);
        _exit(127);
    }
    close(pipefd[1]);
    close(errfd[1]);
    c->out_fd = pipefd[0];
    c->err_fd = errfd[0];
    while (len < sizeof c->line - 1) {
        struct pollfd p = {c->out_fd, POLLIN, 0};
        int left = (int)(deadline - now_ms());
        ssize_t n;
        assert_true(left > 0);
        if (poll(&p, 1, left) <= 0) {
            continue;
        }
        n = read(c->out_fd, &c->line[len], 1);
        assert_true(n == 1);
        if (c->line[len] == '\n') {
            break;
        }
        len++;
    }
    c->line[len] = '\0';
}

/* SIGTERM and expect a clean exit 0 within the deadline. */
static void stop(child_t *c)
{
    int64_t deadline = now_ms() + DEADLINE_MS;
    int status = 0;
    pid_t r = 0;
    assert_int_equal(kill(c->pid, SIGTERM), 0);
    while (r == 0 && now_ms() < deadline) {
        struct pollfd p = {c->out_fd, POLLIN, 0};
        r = waitpid(c->pid, &status, WNOHANG);
        if (r == 0) {
            (void)poll(&p, 1, 10); /* stdout reaches EOF when the child exits */
        }
    }
    if (r == 0) {
        kill(c->pid, SIGKILL);
        waitpid(c->pid, &status, 0);
        fail_msg("humanoid_posix did not exit on SIGTERM");
    }
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    close(c->out_fd);
    {
        /* The child has exited: its stderr is complete and reaches EOF. */
        size_t len = 0;
        ssize_t n;
        while (len < sizeof c->err - 1 &&
               (n = read(c->err_fd, &c->err[len], sizeof c->err - 1 - len)) > 0) {
            len += (size_t)n;
        }
        c->err[len] = '\0';
    }
    close(c->err_fd);
}

static int connect_to(const char *line)
{
    struct sockaddr_in addr;
    unsigned port;
    char host[64];
    int fd;
    assert_int_equal(sscanf(line, "listening tcp %63[^:]:%u", host, &port), 2);
    memset(&addr, 0, sizeof addr);
    addr.sin_family = AF_INET;
    addr.sin_port = htons((uint16_t)port);
    assert_int_equal(inet_pton(AF_INET, host, &addr.sin_addr), 1);
    fd = socket(AF_INET, SOCK_STREAM, 0);
    assert_true(fd >= 0);
    assert_int_equal(connect(fd, (struct sockaddr *)&addr, sizeof addr), 0);
    return fd;
}

static void send_frame(int fd, uint8_t cmd, uint8_t seq, const uint8_t *data, size_t len)
{
    uint8_t wire[FRAME_WIRE_MAX];
    size_t n = frame_encode(cmd, seq, data, len, wire, sizeof wire);
    assert_int_equal(write(fd, wire, n), (ssize_t)n);
}

typedef struct {
    uint8_t cmd;
    uint16_t dlen;
    uint8_t data[FW_MAX_PAYLOAD];
} got_t;

/* Read until a frame with cmd arrives; 1 if it did before the deadline. */
static int wait_frame(int fd, frame_decoder_t *dec, uint8_t cmd, got_t *out)
{
    int64_t deadline = now_ms() + DEADLINE_MS;
    uint8_t byte;
    frame_t f;
    while (now_ms() < deadline) {
        struct pollfd p = {fd, POLLIN, 0};
        if (poll(&p, 1, 50) <= 0) {
            continue;
        }
        if (read(fd, &byte, 1) != 1) {
            return 0;
        }
        if (frame_decode_byte(dec, byte, &f) == FRAME_OK && f.cmd == cmd) {
            out->cmd = f.cmd;
            out->dlen = f.dlen;
            memcpy(out->data, f.data, f.dlen);
            return 1;
        }
    }
    return 0;
}

static got_t got;

static void check_hello(int fd)
{
    frame_decoder_t dec;
    frame_decoder_init(&dec);
    send_frame(fd, 0x01, 0, NULL, 0);
    assert_true(wait_frame(fd, &dec, 0x81, &got));
    assert_int_equal(got.data[0], 0);
    assert_int_equal(got.data[1], 0);
    assert_int_equal(wire_get_u16(&got.data[2]), 1);
    assert_int_equal(got.data[2 + 22], 20); /* a sha1 build-id */
}

static uint32_t cycles_now(int fd, uint8_t seq)
{
    frame_decoder_t dec;
    frame_decoder_init(&dec);
    send_frame(fd, 0x06, seq, NULL, 0);
    assert_true(wait_frame(fd, &dec, 0x86, &got));
    return wire_get_u32(&got.data[2]);
}

static void test_tcp(void **state)
{
    child_t c;
    int fd;
    uint32_t first, later = 0;
    int64_t deadline;
    (void)state;
    spawn(&c, "--listen", "127.0.0.1:0");
    assert_true(strncmp(c.line, "listening tcp 127.0.0.1:", 24) == 0);
    fd = connect_to(c.line);
    check_hello(fd);

    /* Real time drives the cycle: the counter keeps rising at about 100 per second. */
    first = cycles_now(fd, 1);
    deadline = now_ms() + DEADLINE_MS;
    while (now_ms() < deadline && later < first + 20) {
        struct pollfd none = {-1, 0, 0};
        (void)poll(&none, 0, 20);
        later = cycles_now(fd, 2);
    }
    assert_true(later >= first + 20);

    /* The client leaves; the next one is served. */
    close(fd);
    fd = connect_to(c.line);
    check_hello(fd);
    close(fd);
    stop(&c);
}

static void test_pty(void **state)
{
    child_t c;
    struct termios tio;
    char path[200];
    int fd;
    (void)state;
    spawn(&c, "--pty", NULL);
    assert_int_equal(sscanf(c.line, "listening pty %199s", path), 1);
    assert_true(strncmp(path, "/dev/pts/", 9) == 0);
    fd = open(path, O_RDWR | O_NOCTTY);
    assert_true(fd >= 0);
    assert_int_equal(tcgetattr(fd, &tio), 0);
    assert_int_equal(tio.c_lflag & (ECHO | ICANON), 0); /* the program set raw mode */
    check_hello(fd);
    close(fd);
    stop(&c);
}

/* Listening on every address works, with a warning on stderr; loopback has none. */
static void test_non_loopback_warns(void **state)
{
    child_t c;
    (void)state;
    spawn(&c, "--listen", "0.0.0.0:0");
    assert_true(strncmp(c.line, "listening tcp 0.0.0.0:", 22) == 0);
    stop(&c);
    assert_non_null(strstr(c.err, "warning"));
    assert_non_null(strstr(c.err, "anyone on the network can read and write the robot's memory"));

    spawn(&c, "--listen", "127.0.0.1:0");
    assert_true(strncmp(c.line, "listening tcp 127.0.0.1:", 24) == 0);
    stop(&c);
    assert_null(strstr(c.err, "warning"));
}

static void test_bad_arguments(void **state)
{
    static const char *const cases[][3] = {
        {"--listen", NULL, NULL},
        {"--bogus", NULL, NULL},
        {"--listen", "127.0.0.1:0", "--pty"},
        {"--listen", "no-port", NULL},
        {"--listen", "127.0.0.1:99999", NULL}, /* not port 34463 */
        {"--listen", "127.0.0.1:65536", NULL},
        {"--listen", "127.0.0.1:-1", NULL},
        {"--listen", "127.0.0.1:80x", NULL},
        {"--listen", "127.0.0.1:", NULL},
        {"--listen", "127.0.0.1:655350000000000000000000", NULL},
    };
    unsigned i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int status = 0;
        pid_t r = 0;
        int64_t deadline = now_ms() + DEADLINE_MS;
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            int devnull = open("/dev/null", O_WRONLY);
            dup2(devnull, STDOUT_FILENO);
            dup2(devnull, STDERR_FILENO);
            if (chdir(scratch) != 0) {
                _exit(127);
            }
            execl(exe, exe, cases[i][0], cases[i][1], cases[i][2], (char *)NULL);
            _exit(127);
        }
        /* A program that took the arguments would serve forever: wait with a deadline. */
        while (r == 0 && now_ms() < deadline) {
            struct timespec pause = {0, 10000000};
            r = waitpid(pid, &status, WNOHANG);
            if (r == 0) {
                nanosleep(&pause, NULL);
            }
        }
        if (r == 0) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            fail_msg("humanoid_posix accepted --listen %s", cases[i][1]);
        }
        assert_int_equal(r, pid);
        assert_true(WIFEXITED(status));
        assert_int_not_equal(WEXITSTATUS(status), 0);
        assert_int_not_equal(WEXITSTATUS(status), 127);
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tcp),
        cmocka_unit_test(test_pty),
        cmocka_unit_test(test_non_loopback_warns),
        cmocka_unit_test(test_bad_arguments),
    };
    if (argc < 3) {
        fprintf(stderr, "usage: %s HUMANOID_POSIX SCRATCH_DIR\n", argv[0]);
        return 2;
    }
    exe = argv[1];
    scratch = argv[2];
    signal(SIGPIPE, SIG_IGN);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
