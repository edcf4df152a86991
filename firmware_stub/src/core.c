/* Boot, the main-loop pass, the watchdog and the report scheduler of the protocol core. */
#include "core.h"

#include "board.h"  /* hal_* */
#include "config.h" /* DEFAULT_WATCHDOG_TTL_MS */
#include "frame.h"  /* frame_feed, frame_tx, frame_send */

struct core_state core;

#define STATUS_DIPS 0x0F
#define STATUS_WATCHDOG 0x10
#define STATUS_ESTOP 0x20
#define STATUS_RX_ERROR 0x40

void core_boot(void)
{
    u8 *p = (u8 *)&core;
    u8 i;
    for (i = 0; i < sizeof(core); i++)
        p[i] = 0; /* also on a warm restart, where no startup code clears RAM */
    core.ttl_ms = DEFAULT_WATCHDOG_TTL_MS;
    core.boot_id = hal_boot_id();
    /* A delimiter first: a host parser left mid-frame by a reset is back in step. */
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

static void send_report(u32 now)
{
    u8 *b = frame_tx;
    u8 n = 6;
    u8 ch;
    u32 next = core.next_report_ms + core.period_ms;

    /* A late report does not make the next ones come faster. */
    if ((s32)(next - now) <= 0)
        next = now + core.period_ms;
    core.next_report_ms = next;

    b[0] = TYPE_REPORT;
    b[1] = (u8)now;
    b[2] = (u8)(now >> 8);
    b[3] = core.last_seq;
    b[4] = (u8)((hal_dips() & STATUS_DIPS) | (core.watchdog_hold ? STATUS_WATCHDOG : 0) |
                (core.estop ? STATUS_ESTOP : 0) | (core.rx_error ? STATUS_RX_ERROR : 0));
    b[5] = hal_digital();
    for (ch = 0; ch < MAX_ANALOG_CHANNELS; ch++)
        if (core.channels >> ch & 1)
            b[n++] = hal_analog(ch);
    core.rx_error = 0;
    frame_send(n);
}

void core_poll(u32 now)
{
    core.now = now;
    if (!core.watchdog_hold && (u32)(now - core.last_rx_ms) >= core.ttl_ms) {
        core.watchdog_hold = 1;
        hal_motors(0, 0);
    }
    /* A due report waits for an idle transmitter and then carries the readings of that moment:
       reports never queue up behind each other (docs/protocol.md 3.6). */
    if (core.period_ms != 0 && (s32)(now - core.next_report_ms) >= 0 && !hal_uart_tx_busy())
        send_report(now);
}

void core_step(void)
{
    u32 now = hal_ms();
    u8 byte;
    while (hal_uart_get(&byte))
        core_rx(byte, now);
    core_poll(now);
}
