/* Hardware layer of the Linux-process build: sensors from and actuators to the side channel. */
#define _POSIX_C_SOURCE 200112L
#include "host.h"

#include <errno.h>  /* errno, EAGAIN */
#include <stdio.h>  /* sprintf */
#include <string.h> /* memcpy, memset, strlen */
#include <time.h>   /* clock_gettime */
#include <unistd.h> /* read, write */

#include "../src/board.h" /* the interface implemented here */

struct host_world world;

static struct timespec started;

/* Received bytes read ahead from the UART fd, and bytes still to be written to it. */
static u8 rx_buf[256];
static unsigned rx_len, rx_pos;
#define TX_CAP 4096
static u8 tx_buf[TX_CAP];
static unsigned tx_len;
static u32 drained_at; /* --tx-ring: board time up to which the ring has sent its bytes */

void host_clock_start(void)
{
    clock_gettime(CLOCK_MONOTONIC, &started);
}

u32 hal_ms(void)
{
    struct timespec now;
    if (world.lockstep)
        return world.clock_ms;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (u32)((now.tv_sec - started.tv_sec) * 1000 + (now.tv_nsec - started.tv_nsec) / 1000000);
}

u8 hal_analog(u8 channel)
{
    return channel < HOST_ANALOG ? world.analog[channel] : 0;
}

u8 hal_digital(void)
{
    return world.digital;
}

u8 hal_dips(void)
{
    return world.dips;
}

/* Write one line (without its newline) to the side channel; a broken channel is ignored so that
   the board keeps running as a real one would without its observer. */
void host_event(const char *line)
{
    char buf[256];
    size_t n = strlen(line);
    size_t done = 0;
    if (world.side_fd < 0 || n + 1 > sizeof(buf))
        return;
    memcpy(buf, line, n);
    buf[n++] = '\n';
    while (done < n) {
        ssize_t w = write(world.side_fd, buf + done, n - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return;
        done += (size_t)w;
    }
}

void hal_motors(s8 left, s8 right)
{
    char line[32];
    world.motor[0] = left;
    world.motor[1] = right;
    sprintf(line, "M %d %d", left, right);
    host_event(line);
}

void hal_servo(u8 port, u8 angle)
{
    char line[32];
    world.servo = angle;
    sprintf(line, "V %u %u", port, angle);
    host_event(line);
}

void hal_led(u8 n, u8 on)
{
    char line[32];
    world.leds = (u8)(on ? world.leds | 1 << n : world.leds & ~(1 << n));
    sprintf(line, "L %u %u", n, on);
    host_event(line);
}

void hal_lcd_clear(void)
{
    memset(world.lcd, ' ', sizeof(world.lcd));
    host_event("C");
}

void hal_lcd_text(u8 row, u8 column, const u8 *text, u8 len)
{
    char line[64];
    int n;
    u8 i;
    memcpy(&world.lcd[row][column], text, len);
    n = sprintf(line, "X %u %u ", row, column);
    for (i = 0; i < len; i++)
        n += sprintf(line + n, "%02x", text[i]);
    host_event(line);
}

u16 hal_boot_id(void)
{
    return world.boot_id;
}

u8 hal_uart_get(u8 *byte)
{
    if (rx_pos == rx_len) {
        ssize_t n = read(world.uart_fd, rx_buf, sizeof(rx_buf));
        if (n <= 0)
            return 0; /* EAGAIN: nothing received; EIO: no one on the other end */
        rx_len = (unsigned)n;
        rx_pos = 0;
    }
    *byte = rx_buf[rx_pos++];
    return 1;
}

/* Bytes go to a buffer flushed after every main-loop pass. A full buffer drops them, as a UART
   sends into an unplugged cable: the board must never hang on its output. */
void hal_uart_put(u8 byte)
{
    if (tx_len < (world.tx_ring ? world.tx_ring : TX_CAP))
        tx_buf[tx_len++] = byte;
    else if (world.tx_ring)
        world.tx_dropped++;
}

/* Room in the 4 KB buffer, after handing the fd what it takes: a socket or a read pty always has
   room, so the core never defers a frame there (the vector tests need BoardEnd's timing). With
   --tx-ring N the HAL plays the 8051's N-byte ring instead (board_host.c tx_ring). */
u8 hal_uart_tx_room(void)
{
    unsigned cap = world.tx_ring ? world.tx_ring : TX_CAP;
    unsigned room;
    if (!world.tx_ring && tx_len > TX_CAP / 2)
        host_uart_flush();
    room = tx_len < cap ? cap - tx_len : 0;
    return (u8)(room > 255 ? 255 : room);
}

/* The main loop runs the watchdog in this build: nothing to lock. */
void hal_watchdog_lock(void)
{
}

void hal_watchdog_unlock(void)
{
}

/* Busy only while the fd takes no more bytes (a full pty or socket): the kernel's buffer plays
   the transmit shift register, so bytes the fd has taken count as sent. */
u8 hal_uart_tx_busy(void)
{
    host_uart_flush();
    return tx_len != 0;
}

/* With --tx-ring the ring sends one byte per millisecond of board time (9600 baud is 1.04 ms a
   byte); an idle line banks nothing. Without it, all the fd takes. */
void host_uart_flush(void)
{
    unsigned limit = tx_len;
    if (world.tx_ring) {
        u32 now = hal_ms();
        u32 sent = (u32)(now - drained_at);
        drained_at = now;
        if (sent < limit)
            limit = (unsigned)sent;
    }
    while (limit != 0) {
        ssize_t w = write(world.uart_fd, tx_buf, limit);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return; /* the reader is slow: the rest goes out when the fd is writable */
        memmove(tx_buf, tx_buf + w, tx_len - (unsigned)w);
        tx_len -= (unsigned)w;
        limit -= (unsigned)w;
    }
}
