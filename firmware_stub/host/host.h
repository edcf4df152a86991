/* The Linux-process board: state shared by its HAL (board_host.c) and its loop (main_host.c). */
#ifndef HOST_H
#define HOST_H

#include "../src/types.h" /* u8, u32 */

#define HOST_ANALOG 16

struct host_world {
    u8 analog[HOST_ANALOG]; /* sensor values set over the side channel */
    u8 digital;
    u8 dips;
    s8 motor[2];            /* actuator values the core last set */
    u8 servo;
    u8 leds;
    u8 lcd[2][16];
    u16 boot_id;
    u8 lockstep;            /* the clock is set over the side channel, not read from Linux */
    u32 clock_ms;           /* the lockstep clock */
    int uart_fd;
    int side_fd;            /* -1: no side channel */
    u8 tx_ring;             /* --tx-ring N: play the 8051's N-byte transmit ring (0: off) */
    unsigned long tx_dropped; /* bytes put into a full ring: the core must never cause one */
};

extern struct host_world world;

void host_clock_start(void);
void host_event(const char *line); /* one line to the side channel */
void host_uart_flush(void);

#endif
