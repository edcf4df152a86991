/* Dispatch of received frames (protocol v3) through the commands.def table: sequencing, acks, NAKs, effects. */
#include "board.h"  /* hal_motors, hal_servo, hal_led, hal_lcd_* */
#include "config.h" /* limits, BoardInfo */
#include "core.h"   /* core, NAK codes */
#include "frame.h"  /* frame_rx, frame_tx, frame_send, frame_sequenced, CMD_* */

/* The verdict on a frame's sequence number (BoardEnd._admit). */
#define ADMIT_NEW 0
#define ADMIT_DUP 1
#define ADMIT_DONE 2 /* refused with a NAK already sent */

/* SetMotors' payload, a u24 little-endian: byte 0 the speeds (left in the low nibble), byte 1
   the backward bits and the deadline's low 6 bits, byte 2 its high 8. */
#define MOTOR_SPEED 0x0F
#define MOTOR_LEFT_BACKWARD 0x01
#define MOTOR_RIGHT_BACKWARD 0x02
#define DEADLINE_MASK (DEADLINE_MODULO - 1u)
#define DEADLINE_HALF (DEADLINE_MODULO / 2u)

typedef u8 (*handler_fn)(const u8 *payload, u8 len);

struct command {
    u8 type;
    u8 min_len;
    u8 max_len;
    u8 flags;
    handler_fn check;
    handler_fn run;
};

/* --- range checks (the codec's, before sequencing) -------------------------------------- */

static u8 check_none(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    return 0;
}

/* Every bit of the payload is used: only a speed over 10 (11..15) is out of range. */
static u8 check_set_motors(const u8 *p, u8 len)
{
    (void)len;
    return (u8)((p[0] & MOTOR_SPEED) > MAX_MOTOR_SPEED || p[0] >> 4 > MAX_MOTOR_SPEED
                    ? NAK_OUT_OF_RANGE
                    : 0);
}

/* 00 02 first: what a v2 board reads as seq and length byte, so that a v2 board answers a v3
   host with its Identify. Anything else there is no IdentifyRequest of v3. */
static u8 check_identify_request(const u8 *p, u8 len)
{
    (void)len;
    return (u8)(p[0] != 0 || p[1] != 2 ? NAK_OUT_OF_RANGE : 0);
}

static u8 check_set_servo(const u8 *p, u8 len)
{
    (void)len;
    return (u8)(p[0] > MAX_SERVO_PORT || p[1] > MAX_SERVO_ANGLE ? NAK_OUT_OF_RANGE : 0);
}

/* Row, column, then printable text that ends on the row. */
static u8 check_lcd_text(const u8 *p, u8 len)
{
    u8 i;
    if (p[0] >= LCD_ROWS || p[1] >= LCD_COLUMNS || len - 2 > LCD_COLUMNS - p[1])
        return NAK_OUT_OF_RANGE;
    for (i = 2; i < len; i++)
        if (p[i] < ' ' || p[i] > '~')
            return NAK_OUT_OF_RANGE;
    return 0;
}

static u16 le16(const u8 *p)
{
    return (u16)(p[0] | (u16)p[1] << 8);
}

static u8 check_configure_reports(const u8 *p, u8 len)
{
    u16 period = le16(p);
    (void)len;
    if (period != 0 && (period < MIN_REPORT_PERIOD_MS || period > MAX_REPORT_PERIOD_MS))
        return NAK_OUT_OF_RANGE;
    return 0;
}

/* Per counter: channel mask u16, on u8, off u8; a counter in use needs off <= on. */
static u8 check_configure_counters(const u8 *p, u8 len)
{
    u8 i;
    (void)len;
    for (i = 0; i < COUNTERS; i++, p += 4)
        if (le16(p) != 0 && p[3] > p[2])
            return NAK_OUT_OF_RANGE;
    return 0;
}

static u8 check_set_watchdog(const u8 *p, u8 len)
{
    u16 ttl = le16(p);
    (void)len;
    return (u8)(ttl < MIN_WATCHDOG_TTL_MS || ttl > MAX_WATCHDOG_TTL_MS ? NAK_OUT_OF_RANGE : 0);
}

/* --- effects (after sequencing; board limits first) ------------------------------------- */

/* What a sequenced run handler returns besides a NAK code: applied (ack, feeds the watchdog). */
#define RUN_APPLIED 0

/* Only an applied frame proves the host's control loop is alive (docs/protocol.md 3.4):
   not a duplicate, a refusal, a damaged or a stale frame, nor a SetMotors that was not taken.
   The state is shared with the watchdog, which may run in the millisecond interrupt. A
   SetMotors feeds it before it drives the motors, so a watchdog interrupt in between cannot
   stop the motors just started and then have its hold cleared. */
static void feed_watchdog(void)
{
    hal_watchdog_lock();
    core.last_rx_ms = core.now;
    core.watchdog_hold = 0;
    hal_watchdog_unlock();
}

/* Unsequenced: a new host session, with its own estimate of the board clock, so the last motor
   deadline taken no longer orders its setpoints. */
static u8 run_identify_request(const u8 *p, u8 len)
{
    (void)len;
    feed_watchdog();
    core.last_seq = (u8)(p[3] - 1); /* the host's next command is next_seq */
    core.synced = 1;
    core.motor_deadline_valid = 0;
    command_send_identify();
    return RUN_APPLIED;
}

static u8 run_ping(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    return RUN_APPLIED;
}

/* Past its deadline by 1..8191 ms (board time mod 16384); up to 8.19 s ahead is in time. */
static u8 stale(u16 deadline)
{
    u16 late = (u16)(((u16)core.now - deadline) & DEADLINE_MASK);
    return (u8)(late != 0 && late < DEADLINE_HALF);
}

/* The last deadline taken orders setpoints only until it has passed: after a pause of half the
   deadline window without a SetMotors, it would look newer than every fresh one. Forgetting it
   lets no old setpoint in, since an older one is late by then (and a late one is taken only
   when it stops). Run before a SetMotors is judged and on every pass (core_poll): the check is
   on the 32-bit clock, which would make a deadline passed 2^31 ms ago look ahead again. */
void command_forget_passed_deadline(void)
{
    if (core.motor_deadline_valid && (s32)(core.now - core.motor_deadline_until) > 0)
        core.motor_deadline_valid = 0;
}

/* Unsequenced setpoint (docs/protocol.md 3.5a), never answered: the reports show what the
   motors do. In order: ignored before the handshake; ignored while the e-stop holds unless it
   stops; a stale one is not applied and flags the next report, except that a stale stop still
   stops (a stop is never harmful), and neither feeds the watchdog; ignored unless its deadline
   is newer than the last one taken while that one has not passed (a repeat, or overtaken);
   else taken. Unsequenced, so what it returns is not used. */
static u8 run_set_motors(const u8 *p, u8 len)
{
    s8 left = (s8)(p[0] & MOTOR_SPEED);
    s8 right = (s8)(p[0] >> 4);
    u16 deadline = (u16)(le16(p + 1) >> 2); /* bits 10..23 */
    u16 newer;
    u16 ahead = 0;
    u8 late;
    (void)len;
    if (p[1] & MOTOR_LEFT_BACKWARD)
        left = (s8)-left;
    if (p[1] & MOTOR_RIGHT_BACKWARD)
        right = (s8)-right;
    if (!core.synced || (core.estop && (left || right)))
        return RUN_APPLIED;
    late = stale(deadline);
    if (late)
        core.stale = 1;
    command_forget_passed_deadline();
    newer = (u16)((deadline - core.motor_deadline) & DEADLINE_MASK);
    /* A late setpoint moves nothing, and only a stop is worth taking late (it is never
       harmful); early or late, one not newer than the last taken (a repeat) is ignored. */
    if ((late && (left || right)) ||
        (core.motor_deadline_valid && (newer == 0 || newer >= DEADLINE_HALF)))
        return RUN_APPLIED;
    core.motor_deadline = deadline;
    core.motor_deadline_valid = 1;
    /* When it passes: a fresh deadline is 0..8192 ms ahead; a late stop's has passed. */
    if (!late) {
        ahead = (u16)((deadline - (u16)core.now) & DEADLINE_MASK);
        feed_watchdog();
    }
    core.motor_deadline_until = core.now + ahead;
    hal_motors(left, right);
    return RUN_APPLIED;
}

static u8 run_set_servo(const u8 *p, u8 len)
{
    (void)len;
    if (p[0] >= BOARD_SERVOS)
        return NAK_OUT_OF_RANGE;
    hal_servo(p[0], p[1]);
    return RUN_APPLIED;
}

/* LEDs whose bit is in the mask take the matching bit of values; the others stay. */
static u8 run_set_leds(const u8 *p, u8 len)
{
    u8 i;
    (void)len;
    if (p[0] >> BOARD_LEDS)
        return NAK_OUT_OF_RANGE;
    for (i = 0; i < BOARD_LEDS; i++)
        if (p[0] >> i & 1)
            hal_led(i, (u8)(p[1] >> i & 1));
    return RUN_APPLIED;
}

static u8 run_lcd_text(const u8 *p, u8 len)
{
    hal_lcd_text(p[0], p[1], p + 2, (u8)(len - 2));
    return RUN_APPLIED;
}

static u8 run_lcd_clear(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    hal_lcd_clear();
    return RUN_APPLIED;
}

static u8 run_configure_reports(const u8 *p, u8 len)
{
    u16 period = le16(p);
    u16 mask = le16(p + 2);
    u8 count = 0;
    u8 ch;
    (void)len;
    for (ch = 0; ch < MAX_ANALOG_CHANNELS; ch++) {
        if (mask >> ch & 1) {
            count++;
            if (ch >= BOARD_ANALOG_CHANNELS)
                return NAK_OUT_OF_RANGE;
        }
    }
    if (count > BOARD_MAX_REPORT_CHANNELS)
        return NAK_OUT_OF_RANGE;
    if (period != 0 && period < BOARD_MIN_REPORT_PERIOD_MS)
        return NAK_OUT_OF_RANGE;
    core.period_ms = period;
    core.channels = mask;
    core.channel_count = count;
    core.next_report_ms = core.now;
    return RUN_APPLIED;
}

static u8 run_configure_counters(const u8 *p, u8 len)
{
    u8 i;
    u8 ch;
    (void)len;
    for (i = 0; i < COUNTERS; i++)
        for (ch = BOARD_ANALOG_CHANNELS; ch < MAX_ANALOG_CHANNELS; ch++)
            if (le16(p + 4 * i) >> ch & 1)
                return NAK_OUT_OF_RANGE;
    for (i = 0; i < COUNTERS; i++, p += 4) {
        core.counter_mask[i] = le16(p);
        core.counter_on[i] = p[2];
        core.counter_off[i] = p[3];
    }
    core.counts = 0;
    core.armed = 0; /* a line under the sensors now is not an edge */
    return RUN_APPLIED;
}

/* The TTL is read by the watchdog, which may run in the millisecond interrupt. */
static u8 run_set_watchdog(const u8 *p, u8 len)
{
    u16 ttl = le16(p);
    (void)len;
    hal_watchdog_lock();
    core.ttl_ms = ttl;
    hal_watchdog_unlock();
    return RUN_APPLIED;
}

/* Unsequenced: applied whenever it arrives, synced or not, and answered by a report out of turn
   (this pass's, once the transmitter is free) whose e-stop bit confirms the hold. */
static u8 run_emergency_stop(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    feed_watchdog(); /* first: the e-stop's report shows the watchdog flag cleared */
    core.estop = 1;
    hal_motors(0, 0);
    core.report_asap = 1;
    return RUN_APPLIED;
}

static u8 run_release(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    core.estop = 0;
    return RUN_APPLIED;
}

/* --- the table ---------------------------------------------------------------------------- */

#define COMMAND(type, name, min_len, max_len, flags, check, run) \
    {type, min_len, max_len, flags, check, run},
static const struct command commands[] = {
#include "commands.def"
};
#undef COMMAND

#define COMMAND_COUNT (sizeof(commands) / sizeof(commands[0]))

/* --- replies ---------------------------------------------------------------------------- */

/* A refusal names the frame it refuses by seq and by the CRC it arrived with (little-endian, like
   every field but the frame CRC), so the host can tell it from a NAK of an earlier frame. */
static void send_nak(u8 seq, u8 code, u16 crc)
{
    u8 *b = frame_tx + BOARD_HEADER_SIZE;
    b[0] = seq;
    b[1] = code;
    b[2] = (u8)crc;
    b[3] = (u8)(crc >> 8);
    frame_send(TYPE_NAK, 4);
}

/* With the stream running the ack rides on the next report; a ping is answered at once. */
static void send_ack(u8 seq, u8 immediate)
{
    if (!immediate && core.period_ms != 0)
        return;
    frame_tx[BOARD_HEADER_SIZE] = seq;
    frame_send(TYPE_ACK, 1);
}

void command_send_identify(void)
{
    u8 *b = frame_tx + BOARD_HEADER_SIZE;
    b[0] = PROTOCOL_VERSION;
    b[1] = FIRMWARE_MAJOR;
    b[2] = FIRMWARE_MINOR;
    b[3] = (u8)core.boot_id;
    b[4] = (u8)(core.boot_id >> 8);
    b[5] = core.last_seq;
    b[6] = BOARD_ANALOG_CHANNELS;
    b[7] = BOARD_DIGITAL_INPUTS;
    b[8] = BOARD_DIP_SWITCHES;
    b[9] = BOARD_MOTORS;
    b[10] = BOARD_SERVOS;
    b[11] = BOARD_LEDS;
    b[12] = (u8)core.ttl_ms;
    b[13] = (u8)(core.ttl_ms >> 8);
    b[14] = BOARD_MIN_REPORT_PERIOD_MS;
    b[15] = BOARD_MAX_REPORT_CHANNELS;
    b[16] = BOARD_RX_WINDOW;
    frame_send(TYPE_IDENTIFY, 17);
}

/* --- dispatch ----------------------------------------------------------------------------- */

/* Judge a sequence number without consuming it: new, a duplicate, or refused with a NAK. */
static u8 admit(u8 seq, u16 crc)
{
    u8 delta;
    if (!core.synced) {
        send_nak(seq, NAK_NOT_SYNCED, crc);
        return ADMIT_DONE;
    }
    delta = (u8)(seq - core.last_seq);
    if (delta == 1)
        return ADMIT_NEW;
    if (delta == 0 || delta >= 128)
        return ADMIT_DUP;
    send_nak(seq, NAK_SEQ_GAP, crc);
    return ADMIT_DONE;
}

/* A frame whose CRC passed, with a seq byte where its type has one. The payload is what
   remains after the header, whose size the type fixes. Refusals (codec or board) consume
   nothing: last_seq advances only for a sequenced command that was applied. */
void command_frame(void)
{
    const struct command *cmd = 0;
    u8 seq = 0; /* an unsequenced frame has none: its NAK names seq 0 */
    u8 header = BOARD_HEADER_SIZE;
    const u8 *payload;
    u16 crc = (u16)((u16)frame_rx[frame_rx_len - 2] << 8 | frame_rx[frame_rx_len - 1]);
    u8 len;
    u8 flags = 0;
    u8 code;
    u8 i;

    if (frame_sequenced(frame_rx[0])) {
        seq = frame_rx[1];
        header = HOST_HEADER_SIZE;
    }
    payload = frame_rx + header;
    len = (u8)(frame_rx_len - header - CRC_SIZE);
    for (i = 0; i < COMMAND_COUNT; i++)
        if (commands[i].type == frame_rx[0])
            cmd = &commands[i];
    if (cmd == 0)
        code = NAK_UNKNOWN_TYPE;
    else if (len < cmd->min_len || len > cmd->max_len)
        code = NAK_BAD_LENGTH;
    else
        code = cmd->check(payload, len);
    if (cmd != 0)
        flags = cmd->flags;
    if (code != 0)
        core.rx_error = 1;

    if (flags & CMD_UNSEQUENCED) {
        if (code != 0) {
            send_nak(seq, code, crc);
            return;
        }
        /* Decides, answers (Identify, a report due at once, or nothing) and feeds the
           watchdog for itself. */
        cmd->run(payload, len);
        return;
    }
    switch (admit(seq, crc)) {
    case ADMIT_DONE:
        return;
    case ADMIT_DUP:
        /* A repeat of a consumed frame is re-acked; one that the codec refuses gets no answer
           (BoardEnd._on_error NAKs only a new frame). */
        if (code == 0)
            send_ack(seq, (u8)(flags & CMD_IMMEDIATE));
        return;
    default:
        break;
    }
    if (code == 0)
        code = cmd->run(payload, len);
    if (code != RUN_APPLIED) {
        send_nak(seq, code, crc);
        return;
    }
    core.last_seq = seq;
    send_ack(seq, (u8)(flags & CMD_IMMEDIATE));
    feed_watchdog();
}
