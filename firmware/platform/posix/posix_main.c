/*
 * posix_main.c - the firmware as a real-time POSIX program, reachable over TCP or a pty.
 *
 *   humanoid_posix (--listen HOST:PORT | --pty) [--storage FILE]
 *
 * One thread runs a ppoll() loop whose timeout is the next 10 ms tick: when the tick time has
 * passed, the loop raises the timer tick (a tick found late while the cycle flag is still set
 * is an overrun, as on the robot) and runs the main loop. The servo buses have no servos on
 * them: the bus master sends into silence and its reply timeouts keep it going. TCP serves one client at a time and
 * goes back to accepting when it leaves: a second client meanwhile gets an error reply to
 * HELLO with status BUSY at once, and a client that sends no valid frame within 3 s of
 * connecting is dropped; port 0 picks a free port. On start the program prints
 * exactly one line, "listening tcp HOST:PORT" or "listening pty /dev/pts/N", and flushes it so
 * a parent process can read where to connect; listening on anything but a loopback address
 * adds a warning on stderr, since whoever connects may read and write the robot's memory.
 * SIGTERM and SIGINT end it cleanly.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "fw_app.h"
#include "fw_config.h"
#include "fw_main.h"
#include "frame.h"
#include "fw_platform.h"
#include "host_devices.h"
#include "host_image.h"
#include "host_ring.h"
#include "host_storage.h"
#include "robot.h"
#include "sched.h"

#define RX_BUFFER 16384u
/* Longest sleep of the loop: the silent buses' reply timeouts are noticed this promptly. */
#define POSIX_BUS_POLL_US 1000u
#define TX_BUFFER 65536u
/* A TCP client that sends no valid frame this long after connecting is dropped, so an idle
 * connection cannot keep the one client slot (and everyone else) locked out. */
#define POSIX_FIRST_FRAME_US 3000000u
/* How long a refused second client is kept (draining its bytes) so it reads the refusal. */
#define POSIX_REFUSAL_LINGER_US 1000000u
#define POSIX_STATUS_BUSY 6u
#define POSIX_ERROR_REPLY 0xFFu
#define POSIX_CMD_HELLO 0x01u

static volatile sig_atomic_t stop_requested;

static uint64_t start_us;
static uint8_t rx_storage[RX_BUFFER];
static uint8_t tx_storage[TX_BUFFER];
/* The rings' pointers and indices and the link's descriptor: protected from PC writes. */
static host_ring_t rx_ring FW_PROTECTED;
static host_ring_t tx_ring FW_PROTECTED;

static int link_fd FW_PROTECTED = -1; /* the connected client socket, or the pty master */
static int link_is_socket FW_PROTECTED;
/* Until the client's first valid frame, its bytes also go through this decoder. */
static frame_decoder_t first_frame FW_PROTECTED;
static int client_proven FW_PROTECTED;
static uint64_t client_since_us;
static int refused_fd FW_PROTECTED = -1; /* a second client being told "busy" */
static int refused_told FW_PROTECTED;
static uint64_t refused_until_us;

static uint64_t monotonic_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static uint32_t posix_time_us(void)
{
    return (uint32_t)(monotonic_us() - start_us);
}

static uint32_t posix_clock_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint32_t)((uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec);
}

static size_t posix_pc_read(uint8_t *buf, size_t max)
{
    return host_ring_get(&rx_ring, buf, max);
}

/* Without a client the bytes have nowhere to go; a UART with no cable loses them too. */
static size_t posix_pc_write(const uint8_t *buf, size_t n)
{
    if (link_fd < 0) {
        return n;
    }
    return host_ring_put(&tx_ring, buf, n);
}

static size_t posix_pc_tx_space(void)
{
    return link_fd < 0 ? TX_BUFFER : host_ring_space(&tx_ring);
}


static const fw_platform_t posix_platform = {
    posix_time_us, posix_clock_ns, posix_pc_read, posix_pc_write, posix_pc_tx_space,
    host_storage_read, host_storage_write, host_irq_lock, host_irq_unlock,
    host_image_firmware_build_id, host_image_firmware_regions, host_mem_accessible,
};

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static int install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    /* No SA_RESTART: ppoll must return EINTR so the loop sees the request at once. */
    if (sigaction(SIGTERM, &sa, NULL) != 0 || sigaction(SIGINT, &sa, NULL) != 0) {
        return -1;
    }
    signal(SIGPIPE, SIG_IGN); /* a vanished client is an EPIPE, not a death */
    return 0;
}

static int set_nonblocking(int fd)
{
    int flags = fcntl(fd, F_GETFL);
    return flags < 0 ? -1 : fcntl(fd, F_SETFL, flags | O_NONBLOCK);
}

/* A decimal port 0..65535 and nothing else (getaddrinfo would take 99999 modulo 65536). */
static int valid_port(const char *port)
{
    unsigned long value = 0;
    const char *c;
    if (*port == '\0') {
        return 0;
    }
    for (c = port; *c; c++) {
        if (*c < '0' || *c > '9') {
            return 0;
        }
        value = value * 10u + (unsigned long)(*c - '0');
        if (value > 65535u) {
            return 0; /* also before the digits could overflow value */
        }
    }
    return 1;
}

static int is_loopback(const struct sockaddr_storage *a)
{
    if (a->ss_family == AF_INET) {
        const struct sockaddr_in *v4 = (const struct sockaddr_in *)a;
        return (ntohl(v4->sin_addr.s_addr) >> 24) == 127u;
    }
    if (a->ss_family == AF_INET6) {
        const struct in6_addr *v6 = &((const struct sockaddr_in6 *)a)->sin6_addr;
        return IN6_IS_ADDR_LOOPBACK(v6) ||
               (IN6_IS_ADDR_V4MAPPED(v6) && v6->s6_addr[12] == 127u);
    }
    return 0;
}

/* "HOST:PORT" or "[V6HOST]:PORT" -> a listening socket; prints the listening line. */
static int open_listener(const char *spec)
{
    char host[256];
    const char *colon = strrchr(spec, ':');
    const char *port;
    struct addrinfo hints, *res = NULL, *ai;
    struct sockaddr_storage bound;
    socklen_t bound_len = sizeof bound;
    char bound_host[NI_MAXHOST], bound_port[NI_MAXSERV];
    size_t host_len;
    int fd = -1, rc, one = 1;

    if (colon == NULL || colon == spec || colon[1] == '\0') {
        fprintf(stderr, "humanoid_posix: --listen wants HOST:PORT, got '%s'\n", spec);
        return -1;
    }
    host_len = (size_t)(colon - spec);
    if (spec[0] == '[' && host_len >= 2 && spec[host_len - 1] == ']') {
        spec++;
        host_len -= 2;
    }
    if (host_len >= sizeof host) {
        fprintf(stderr, "humanoid_posix: host name too long\n");
        return -1;
    }
    memcpy(host, spec, host_len);
    host[host_len] = '\0';
    port = colon + 1;
    if (!valid_port(port)) {
        fprintf(stderr, "humanoid_posix: --listen wants a port from 0 to 65535, got '%s'\n", port);
        return -1;
    }

    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    rc = getaddrinfo(host, port, &hints, &res);
    if (rc != 0) {
        fprintf(stderr, "humanoid_posix: cannot resolve '%s' port '%s': %s\n", host, port,
                gai_strerror(rc));
        return -1;
    }
    for (ai = res; ai != NULL; ai = ai->ai_next) {
        fd = socket(ai->ai_family, ai->ai_socktype | SOCK_CLOEXEC, ai->ai_protocol);
        if (fd < 0) {
            continue;
        }
        setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
        if (bind(fd, ai->ai_addr, ai->ai_addrlen) == 0 && listen(fd, 1) == 0) {
            break;
        }
        close(fd);
        fd = -1;
    }
    freeaddrinfo(res);
    if (fd < 0) {
        fprintf(stderr, "humanoid_posix: cannot listen on %s:%s: %s\n", host, port,
                strerror(errno));
        return -1;
    }
    if (getsockname(fd, (struct sockaddr *)&bound, &bound_len) != 0 ||
        getnameinfo((struct sockaddr *)&bound, bound_len, bound_host, sizeof bound_host,
                    bound_port, sizeof bound_port, NI_NUMERICHOST | NI_NUMERICSERV) != 0) {
        fprintf(stderr, "humanoid_posix: cannot tell the bound address\n");
        close(fd);
        return -1;
    }
    if (!is_loopback(&bound)) {
        fprintf(stderr,
                "humanoid_posix: warning: listening on %s, not a loopback address: anyone on the "
                "network can read and write the robot's memory\n",
                bound_host);
    }
    if (bound.ss_family == AF_INET6) {
        printf("listening tcp [%s]:%s\n", bound_host, bound_port);
    } else {
        printf("listening tcp %s:%s\n", bound_host, bound_port);
    }
    fflush(stdout);
    set_nonblocking(fd);
    return fd;
}

/* A pty in raw mode; returns the master, keeps the slave open in *slave_fd. */
static int open_pty(int *slave_fd)
{
    struct termios tio;
    const char *name;
    int master = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0 ||
        (name = ptsname(master)) == NULL) {
        fprintf(stderr, "humanoid_posix: cannot create a pty: %s\n", strerror(errno));
        if (master >= 0) {
            close(master);
        }
        return -1;
    }
    /*
     * Holding the slave open ourselves keeps the master from reporting a hang-up whenever no
     * client has it open, and lets us set raw mode (no echo, no line editing) right away.
     */
    *slave_fd = open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (*slave_fd < 0 || tcgetattr(*slave_fd, &tio) != 0) {
        fprintf(stderr, "humanoid_posix: cannot open %s: %s\n", name, strerror(errno));
        close(master);
        return -1;
    }
    cfmakeraw(&tio);
    tcsetattr(*slave_fd, TCSANOW, &tio);
    set_nonblocking(master);
    printf("listening pty %s\n", name);
    fflush(stdout);
    return master;
}

static void drop_client(void)
{
    close(link_fd);
    link_fd = -1;
    host_ring_clear(&rx_ring);
    host_ring_clear(&tx_ring);
    fw_link_changed(0);
}

/* Send queued bytes until the kernel buffer is full; 0, or -1 if the link broke. */
static int flush_tx(void)
{
    while (host_ring_count(&tx_ring) > 0) {
        size_t n;
        const uint8_t *p = host_ring_peek(&tx_ring, &n);
        ssize_t sent = link_is_socket ? send(link_fd, p, n, MSG_NOSIGNAL) : write(link_fd, p, n);
        if (sent < 0) {
            if (errno == EINTR) {
                continue;
            }
            return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : -1;
        }
        host_ring_drop(&tx_ring, (size_t)sent);
    }
    return 0;
}

/* Read what is available into the RX ring; 0, or -1 if the peer left or the link broke. */
static int fill_rx(void)
{
    uint8_t buf[4096];
    size_t room = host_ring_space(&rx_ring);
    ssize_t n;
    if (room == 0) {
        return 0;
    }
    n = read(link_fd, buf, room < sizeof buf ? room : sizeof buf);
    if (n < 0) {
        return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
    }
    if (n == 0) {
        return link_is_socket ? -1 : 0;
    }
    host_ring_put(&rx_ring, buf, (size_t)n);
    if (!client_proven) {
        frame_t frame;
        ssize_t i;
        for (i = 0; i < n && !client_proven; i++) {
            client_proven = frame_decode_byte(&first_frame, buf[i], &frame) == FRAME_OK;
        }
    }
    return 0;
}

static void close_refused(void)
{
    if (refused_fd >= 0) {
        close(refused_fd);
        refused_fd = -1;
    }
}

/*
 * One client at a time: a second one is answered, as soon as it speaks (its HELLO), with an
 * error reply to HELLO with status BUSY (the host says "busy: another client is attached")
 * instead of waiting unanswered. Not at accept: a pyserial socket discards what arrives while
 * it opens. The socket is then half-closed and drained for a moment rather than closed, since
 * closing it with bytes unread would reset the connection and could discard the refusal.
 */
static void refuse_client(int listen_fd)
{
    int client = accept4(listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (client < 0) {
        return;
    }
    close_refused();
    refused_fd = client;
    refused_told = 0;
    refused_until_us = monotonic_us() + POSIX_REFUSAL_LINGER_US;
}

static void drain_refused(void)
{
    static const uint8_t busy[3] = {0u, POSIX_STATUS_BUSY, POSIX_CMD_HELLO};
    uint8_t buf[256];
    ssize_t n;
    int got = 0;
    do {
        n = read(refused_fd, buf, sizeof buf);
        got |= n > 0;
    } while (n > 0);
    if (got && !refused_told) {
        uint8_t wire[FRAME_WIRE_SIZE(sizeof busy)];
        size_t len = frame_encode(POSIX_ERROR_REPLY, 0u, busy, sizeof busy, wire, sizeof wire);
        if (len > 0u) {
            (void)send(refused_fd, wire, len, MSG_NOSIGNAL);
        }
        shutdown(refused_fd, SHUT_WR);
        refused_told = 1;
    }
    if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        close_refused();
    }
}

static void usage(void)
{
    fprintf(stderr,
            "usage: humanoid_posix (--listen HOST:PORT | --pty) [--storage FILE]\n"
            "  --listen HOST:PORT  serve the PC protocol over TCP (port 0 picks a free port;\n"
            "                      a non-loopback HOST lets anyone on the network in)\n"
            "  --pty               serve it on a new pseudo-terminal\n"
            "  --storage FILE      parameter storage (default humanoid_params.bin)\n");
}

static void run(int listen_fd)
{
    uint64_t next_tick = monotonic_us() + FW_CYCLE_PERIOD_US;
    while (!stop_requested) {
        struct pollfd pfd[3];
        struct timespec timeout;
        nfds_t nfds;
        nfds_t i;
        uint64_t now = monotonic_us();
        uint64_t wait_us;
        int rc;

        while (now >= next_tick) {
            sched_timer_tick();
            next_tick += FW_CYCLE_PERIOD_US;
        }
        /* No body here: the buses are silent and only the bus master's timeouts move them on,
         * so they are polled from the loop (at least every POSIX_BUS_POLL_US). */
        (void)host_bus_service();
        robot_bus_poll();
        fw_poll();
        if (link_fd >= 0 && flush_tx() != 0) {
            drop_client();
        }

        if (link_is_socket && link_fd >= 0 && !client_proven &&
            monotonic_us() - client_since_us > POSIX_FIRST_FRAME_US) {
            drop_client();
        }
        if (refused_fd >= 0 && monotonic_us() > refused_until_us) {
            close_refused();
        }

        nfds = 0;
        if (link_fd >= 0) {
            pfd[nfds].fd = link_fd;
            pfd[nfds].events = (short)((host_ring_space(&rx_ring) > 0 ? POLLIN : 0) |
                                       (host_ring_count(&tx_ring) > 0 ? POLLOUT : 0));
            nfds++;
        }
        if (listen_fd >= 0) {
            pfd[nfds].fd = listen_fd;
            pfd[nfds].events = POLLIN;
            nfds++;
        }
        if (refused_fd >= 0) {
            pfd[nfds].fd = refused_fd;
            pfd[nfds].events = POLLIN;
            nfds++;
        }
        for (i = 0; i < nfds; i++) {
            pfd[i].revents = 0;
        }
        now = monotonic_us();
        wait_us = next_tick > now ? next_tick - now : 0;
        if (host_ring_count(&rx_ring) > 0) {
            wait_us = 0; /* requests a due cycle went before are still to be handled */
        } else if (wait_us > POSIX_BUS_POLL_US) {
            wait_us = POSIX_BUS_POLL_US;
        }
        timeout.tv_sec = (time_t)(wait_us / 1000000u);
        timeout.tv_nsec = (long)(wait_us % 1000000u) * 1000L;
        rc = ppoll(pfd, nfds, &timeout, NULL);
        if (rc <= 0) {
            continue; /* timeout, or EINTR from a signal: the loop head handles both */
        }
        for (i = 0; i < nfds; i++) {
            short revents = pfd[i].revents;
            if (revents == 0) {
                continue;
            }
            if (pfd[i].fd == refused_fd) {
                drain_refused();
            } else if (pfd[i].fd == listen_fd) {
                if (link_fd >= 0) {
                    refuse_client(listen_fd);
                    continue;
                }
                int client = accept4(listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);
                if (client >= 0) {
                    int one = 1;
                    setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
                    link_fd = client;
                    client_proven = 0;
                    client_since_us = monotonic_us();
                    frame_decoder_init(&first_frame);
                    fw_link_changed(1);
                }
            } else if (pfd[i].fd == link_fd) {
                if ((revents & POLLIN) && fill_rx() != 0) {
                    drop_client();
                } else if (link_is_socket && (revents & (POLLERR | POLLHUP | POLLNVAL))) {
                    drop_client();
                } else if ((revents & POLLOUT) && flush_tx() != 0) {
                    drop_client();
                }
            }
        }
    }
}

int main(int argc, char **argv)
{
    const char *listen_spec = NULL;
    const char *storage = "humanoid_params.bin";
    int use_pty = 0;
    int listen_fd = -1, pty_slave = -1;
    int i;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--listen") == 0 && i + 1 < argc) {
            listen_spec = argv[++i];
        } else if (strcmp(argv[i], "--pty") == 0) {
            use_pty = 1;
        } else if (strcmp(argv[i], "--storage") == 0 && i + 1 < argc) {
            storage = argv[++i];
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage();
            return 0;
        } else {
            fprintf(stderr, "humanoid_posix: unexpected argument '%s'\n", argv[i]);
            usage();
            return 2;
        }
    }
    if ((listen_spec == NULL) == (use_pty == 0)) {
        fprintf(stderr, "humanoid_posix: give exactly one of --listen and --pty\n");
        usage();
        return 2;
    }
    if (install_signals() != 0 || host_storage_set_path(storage) != 0) {
        fprintf(stderr, "humanoid_posix: cannot set up signals or storage path\n");
        return 1;
    }

    start_us = monotonic_us();
    host_ring_init(&rx_ring, rx_storage, sizeof rx_storage);
    host_ring_init(&tx_ring, tx_storage, sizeof tx_storage);
    host_devices_init(posix_time_us);
    if (fw_init(&posix_platform, &host_device_hooks) != 0) {
        fprintf(stderr, "humanoid_posix: firmware init failed\n");
        return 1;
    }
    fw_app_init();
    fw_start();

    if (use_pty) {
        link_fd = open_pty(&pty_slave);
        if (link_fd < 0) {
            return 1;
        }
        link_is_socket = 0;
        fw_link_changed(1);
    } else {
        listen_fd = open_listener(listen_spec);
        if (listen_fd < 0) {
            return 1;
        }
        link_is_socket = 1;
    }

    run(listen_fd);

    if (link_fd >= 0) {
        close(link_fd);
    }
    close_refused();
    if (listen_fd >= 0) {
        close(listen_fd);
    }
    if (pty_slave >= 0) {
        close(pty_slave);
    }
    return 0;
}
