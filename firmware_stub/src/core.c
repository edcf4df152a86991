/* Boot, the main-loop pass, the watchdog and the report scheduler of the protocol core. */
#include "core.h"

#include "board.h"  /* hal_* */
#include "config.h" /* DEFAULT_WATCHDOG_TTL_MS, MAX_REPLY_WIRE, BOARD_WIRE_SIZE */
#include "frame.h"  /* frame_feed, frame_tx, frame_send */

struct core_state core;

#define STATUS_DIPS 0x0F
#define STATUS_WATCHDOG 0x10
#define STATUS_ESTOP 0x20
#define STATUS_RX_ERROR 0x40
#define STATUS_STALE 0x80

void core_boot(void)
{
    u8 *p = (u8 *)&core;
    u8 i;
    hal_watchdog_lock(); /* a watchdog in the interrupt must not see a TTL of 0 meanwhile */
    for (i = 0; i < sizeof(core); i++)
        p[i] = 0; /* also on a warm restart, where no startup code clears RAM */
    core.ttl_ms = DEFAULT_WATCHDOG_TTL_MS;
    hal_watchdog_unlock();
    core.boot_id = hal_boot_id();
    /* A delimiter first: a host parser left mid-frame by a reset is back in step. The transmit
       buffer is empty at boot, so these 23 bytes fit. */
    hal_uart_put(0);
    command_send_identify();
}

void core_rx(u8 byte, u32 now)
{
    u8 answer;
    core.now = now;
    answer = frame_feed(byte);
    if (answer == FRAME_READY)
        command_frame();
    else if (answer == FRAME_DROPPED)
        core.rx_error = 1;
}

/* Build and send the report of this moment; it carries and then clears the rx_error and stale
   flags. The caller has checked that it fits. */
static void report(u32 now)
{
    u8 *b = frame_tx + BOARD_HEADER_SIZE;
    u8 n = 6;
    u8 ch;
    core_count(); /* the readings of a report are a sample too */
    b[0] = (u8)now;
    b[1] = (u8)(now >> 8);
    b[2] = core.last_seq;
    b[3] = (u8)((hal_dips() & STATUS_DIPS) | (core.watchdog_hold ? STATUS_WATCHDOG : 0) |
                (core.estop ? STATUS_ESTOP : 0) | (core.rx_error ? STATUS_RX_ERROR : 0) |
                (core.stale ? STATUS_STALE : 0));
    b[4] = hal_digital();
    b[5] = core.counts;
    for (ch = 0; ch < MAX_ANALOG_CHANNELS; ch++)
        if (core.channels >> ch & 1)
            b[n++] = hal_analog(ch);
    core.rx_error = 0;
    core.stale = 0;
    frame_send(TYPE_REPORT, n);
}

/* A scheduled report moves the schedule on (a late one does not make the next ones come
   faster); the e-stop's answer out of turn leaves it alone. */
static void send_due_report(u32 now)
{
    if (core.period_ms != 0 && (s32)(now - core.next_report_ms) >= 0) {
        u32 next = core.next_report_ms + core.period_ms;
        if ((s32)(next - now) <= 0)
            next = now + core.period_ms;
        core.next_report_ms = next;
    }
    core.report_asap = 0;
    report(now);
}

/* Called by the main loop, or every millisecond by the timer interrupt (CORE_WATCHDOG_IN_ISR):
   then it reads last_rx_ms and ttl_ms, which the main loop writes only under
   hal_watchdog_lock, and the HAL's hal_motors must be safe to call from the interrupt. */
void core_watchdog(u32 now)
{
    if (!core.watchdog_hold && (u32)(now - core.last_rx_ms) >= core.ttl_ms) {
        core.watchdog_hold = 1;
        hal_motors(0, 0);
    }
}

/* Sampled on every main-loop pass, far more often than reports go out, so a crossing passed
   between two reports, or while reports are lost on the wire, is still counted. */
void core_count(void)
{
    u8 i;
    u8 ch;
    for (i = 0; i < COUNTERS; i++) {
        u16 mask = core.counter_mask[i];
        u8 bit = (u8)(1 << i);
        u8 above = 0;
        u8 all_below = 1;
        /* One shift by one a channel, up to the highest one in the mask: this runs on every
           pass, and a 16-bit shift by a variable count is a loop of its own on the 8051. */
        for (ch = 0; mask != 0; ch++, mask >>= 1) {
            if (mask & 1) {
                u8 v = hal_analog(ch);
                if (v > core.counter_on[i])
                    above = 1;
                if (v >= core.counter_off[i])
                    all_below = 0;
            }
        }
        if (core.counter_mask[i] == 0)
            continue;
        if (core.armed & bit) {
            if (above) {
                u8 shift = (u8)(4 * i);
                u8 count = (u8)(((core.counts >> shift) + 1) & (COUNTER_MODULO - 1));
                core.counts = (u8)((core.counts & ~(0x0F << shift)) | count << shift);
                core.armed &= (u8)~bit;
            }
        } else if (all_below) {
            core.armed |= bit;
        }
    }
}

void core_poll(u32 now)
{
    core.now = now;
#ifndef CORE_WATCHDOG_IN_ISR
    core_watchdog(now);
#endif
    command_forget_passed_deadline();
    /* A due report waits for an idle transmitter (so it always fits) and then carries the
       readings of that moment: reports never queue up behind each other, and answers to frames
       go first (docs/protocol.md 3.6). The e-stop's report goes as soon as it fits: a steady
       flow of answers must not hold back the confirmation of a stop. */
    if (core.report_asap ? hal_uart_tx_room() >= BOARD_WIRE_SIZE(6 + core.channel_count)
                         : core.period_ms != 0 && (s32)(now - core.next_report_ms) >= 0 &&
                               !hal_uart_tx_busy())
        send_due_report(now);
}

/* Bytes are taken from the receive ring as long as any answer fits: only a frame's delimiter
   can make the core send, so a delimiter that comes while the transmit ring has less room than
   the largest answer (MAX_REPLY_WIRE) stays in the core, and so do the bytes behind it in the
   receive ring, until the ring has drained. Deferring keeps the 32-byte ring (and RAM) as it is;
   a ring sized for the worst burst cannot exist, since answers (a 9-byte NAK for a 6-byte
   Ping) can outgrow the frames that cause them. Senders never wait, and the receive ring, not
   the transmitter, takes the back-pressure: it holds the host's next 32 bytes, and the host
   never has more in flight than rx_window. */
void core_step(void)
{
    u32 now = hal_ms();
    u8 byte;
    for (;;) {
        if (core.held)
            byte = 0;
        else if (!hal_uart_get(&byte))
            break;
        if (byte == 0 && hal_uart_tx_room() < MAX_REPLY_WIRE) {
            core.held = 1;
            break;
        }
        core.held = 0;
        core_rx(byte, now);
    }
    core_count();
    core_poll(now);
}
