/* The Linux-process board: a UART on a pty or an inherited fd, a side channel, the core's loop. */
#define _XOPEN_SOURCE 600
#include <errno.h>   /* errno */
#include <fcntl.h>   /* fcntl, O_NONBLOCK, O_RDWR, O_NOCTTY */
#include <poll.h>    /* poll */
#include <signal.h>  /* signal, SIGPIPE */
#include <stdio.h>   /* printf, sprintf, fprintf */
#include <stdlib.h>  /* strtol, posix_openpt, grantpt, unlockpt, ptsname, exit */
#include <string.h>  /* strcmp, memmove, memchr */
#include <termios.h> /* tcgetattr, tcsetattr */
#include <unistd.h>  /* read, symlink, unlink */

#include "../src/board.h"  /* hal_ms, hal_uart_tx_busy */
#include "../src/config.h" /* POWERUP_SERVO_ANGLE */
#include "../src/core.h"  /* core_boot, core_step, core */
#include "host.h"        /* world, host_* */

#define SIDE_LINE_MAX 256

static const char usage[] =
    "usage: aksen-host [--pty PATH | --uart-fd N] [--side-fd N] [--lockstep] [--boot-id N]\n"
    "                  [--tx-ring N]\n"
    "  --pty PATH   make a pty, link PATH to its slave, print 'pty <name>'\n"
    "  --uart-fd N  use the inherited fd N (a pty master or a socket) as the UART\n"
    "  --side-fd N  the side channel's inherited fd (docs/firmware.md)\n"
    "  --lockstep   the clock moves only by the side channel's 'T <ms>'\n"
    "  --boot-id N  Identify.boot_id (default: from the process id)\n";
static const char usage_more[] = /* C89 caps a string literal at 509 characters */
    "  --tx-ring N  play the 8051's N-byte transmit ring, one byte out per board ms\n";

static void die(const char *what)
{
    fprintf(stderr, "aksen-host: %s: %s\n", what, strerror(errno));
    exit(2);
}

static long number(const char *text)
{
    char *end;
    long v = strtol(text, &end, 0);
    if (*text == '\0' || *end != '\0') {
        fprintf(stderr, "aksen-host: not a number: %s\n%s%s", text, usage, usage_more);
        exit(2);
    }
    return v;
}

static void set_nonblocking(int fd)
{
    int flags = fcntl(fd, F_GETFL);
    if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0)
        die("fcntl");
}

/* A raw pty whose slave end stays open here, so the master never reads EOF while no client is
   attached (as Klipper's linux MCU does). */
static int open_pty(const char *link)
{
    struct termios tio;
    const char *name;
    int master = posix_openpt(O_RDWR | O_NOCTTY);
    int slave;
    if (master < 0 || grantpt(master) < 0 || unlockpt(master) < 0)
        die("posix_openpt");
    name = ptsname(master);
    if (name == NULL)
        die("ptsname");
    slave = open(name, O_RDWR | O_NOCTTY);
    if (slave < 0 || tcgetattr(slave, &tio) < 0)
        die("open pty slave");
    tio.c_iflag = 0;
    tio.c_oflag = 0;
    tio.c_lflag = 0;
    tio.c_cflag = (tio.c_cflag & ~(tcflag_t)(CSIZE | PARENB)) | CS8 | CREAD | CLOCAL;
    tio.c_cc[VMIN] = 1;
    tio.c_cc[VTIME] = 0;
    if (tcsetattr(slave, TCSANOW, &tio) < 0)
        die("tcsetattr");
    unlink(link);
    if (symlink(name, link) < 0)
        die("symlink");
    printf("pty %s\n", name);
    fflush(stdout);
    return master;
}

/* Write what waits for the UART; in lockstep a step is complete only once it is all out. */
static void flush_all(void)
{
    struct pollfd pfd;
    int spins = 0;
    host_uart_flush();
    while (!world.tx_ring && hal_uart_tx_busy() && spins++ < 100) {
        pfd.fd = world.uart_fd;
        pfd.events = POLLOUT;
        poll(&pfd, 1, 10);
        host_uart_flush();
    }
}

static void send_state(void)
{
    char line[256];
    int n;
    u8 r, c;
    n = sprintf(line,
                "= t=%u motors=%d,%d servo=%u leds=%u estop=%u watchdog=%u synced=%u txdrop=%lu",
                (unsigned)hal_ms(), world.motor[0], world.motor[1], world.servo, world.leds,
                core.estop, core.watchdog_hold, core.synced, world.tx_dropped);
    for (r = 0; r < 2; r++) {
        n += sprintf(line + n, " lcd%u=", r);
        for (c = 0; c < 16; c++)
            n += sprintf(line + n, "%02x", world.lcd[r][c]);
    }
    host_event(line);
}

/* Split a side-channel line into at most 17 fields in place. */
static int fields(char *line, char **out)
{
    int n = 0;
    char *p = line;
    while (*p && n < 17) {
        while (*p == ' ')
            *p++ = '\0';
        if (!*p)
            break;
        out[n++] = p;
        while (*p && *p != ' ')
            p++;
    }
    return n;
}

static void side_command(char *line)
{
    char *f[17];
    char reply[48];
    int n = fields(line, f);
    int i;
    if (n == 0)
        return;
    if (!strcmp(f[0], "A")) {
        for (i = 1; i < n && i <= HOST_ANALOG; i++)
            world.analog[i - 1] = (u8)number(f[i]);
    } else if (!strcmp(f[0], "a") && n == 3 && number(f[1]) >= 0 && number(f[1]) < HOST_ANALOG) {
        world.analog[number(f[1])] = (u8)number(f[2]);
    } else if (!strcmp(f[0], "D") && n == 2) {
        world.digital = (u8)number(f[1]);
    } else if (!strcmp(f[0], "S") && n == 2) {
        world.dips = (u8)number(f[1]);
    } else if (!strcmp(f[0], "T") && n == 2) {
        if (world.lockstep)
            world.clock_ms = (u32)strtoul(f[1], NULL, 0);
        core_step();
        flush_all();
        sprintf(reply, "T %u", (unsigned)hal_ms());
        host_event(reply);
    } else if (!strcmp(f[0], "?")) {
        send_state();
    } else {
        host_event("! unknown side command");
    }
}

/* Read the side channel; returns 0 when the world has gone (then the board ends too). */
static int side_read(void)
{
    static char buf[SIDE_LINE_MAX];
    static size_t len;
    char *nl;
    ssize_t n = read(world.side_fd, buf + len, sizeof(buf) - 1 - len);
    if (n < 0)
        return errno == EAGAIN || errno == EINTR;
    if (n == 0)
        return 0;
    len += (size_t)n;
    while ((nl = memchr(buf, '\n', len)) != NULL) {
        size_t used = (size_t)(nl - buf) + 1;
        *nl = '\0';
        side_command(buf);
        memmove(buf, buf + used, len - used);
        len -= used;
    }
    if (len == sizeof(buf) - 1)
        len = 0; /* an overlong line is dropped whole */
    return 1;
}

int main(int argc, char **argv)
{
    const char *pty_link = NULL;
    struct pollfd pfd[2];
    int i;

    world.uart_fd = -1;
    world.side_fd = -1;
    world.boot_id = (u16)getpid();
    memset(world.lcd, ' ', sizeof(world.lcd)); /* power-up: LCD clear, motors off, claw closed */
    world.servo = POWERUP_SERVO_ANGLE;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--pty") && i + 1 < argc)
            pty_link = argv[++i];
        else if (!strcmp(argv[i], "--uart-fd") && i + 1 < argc)
            world.uart_fd = (int)number(argv[++i]);
        else if (!strcmp(argv[i], "--side-fd") && i + 1 < argc)
            world.side_fd = (int)number(argv[++i]);
        else if (!strcmp(argv[i], "--boot-id") && i + 1 < argc)
            world.boot_id = (u16)number(argv[++i]);
        else if (!strcmp(argv[i], "--tx-ring") && i + 1 < argc)
            world.tx_ring = (u8)number(argv[++i]);
        else if (!strcmp(argv[i], "--lockstep"))
            world.lockstep = 1;
        else {
            fputs(usage, stderr);
            fputs(usage_more, stderr);
            return 2;
        }
    }
    if (world.uart_fd < 0)
        world.uart_fd = open_pty(pty_link != NULL ? pty_link : "/tmp/aksen-host-uart");
    if (world.lockstep && world.side_fd < 0) {
        fputs("aksen-host: --lockstep needs --side-fd\n", stderr);
        return 2;
    }
    signal(SIGPIPE, SIG_IGN);
    set_nonblocking(world.uart_fd);
    host_clock_start();
    core_boot();
    flush_all();

    for (;;) {
        int nfds = 1;
        pfd[0].fd = world.uart_fd;
        /* In lockstep the board runs only inside 'T' steps, so it does not wait on the UART. */
        pfd[0].events = (short)((world.lockstep ? 0 : POLLIN) | (hal_uart_tx_busy() ? POLLOUT : 0));
        if (world.side_fd >= 0) {
            pfd[1].fd = world.side_fd;
            pfd[1].events = POLLIN;
            nfds = 2;
        }
        if (poll(pfd, (nfds_t)nfds, world.lockstep ? -1 : 1) < 0 && errno != EINTR)
            die("poll");
        if (nfds == 2 && (pfd[1].revents & (POLLIN | POLLHUP | POLLERR)) && !side_read())
            return 0;
        if ((pfd[0].revents & (POLLHUP | POLLERR)) && !(pfd[0].revents & POLLIN))
            return 0; /* the socket used as the UART was closed */
        if (!world.lockstep)
            core_step();
        host_uart_flush();
    }
}
