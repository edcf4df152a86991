/* Dispatch of received frames through the commands.def table: sequencing, acks, NAKs, effects. */
#include "board.h"  /* hal_motors, hal_servo, hal_led, hal_lcd_* */
#include "config.h" /* limits, BoardInfo */
#include "core.h"   /* core, NAK codes */
#include "frame.h"  /* frame_rx, frame_tx, frame_send */

#define CMD_UNSEQUENCED 0x01
#define CMD_IMMEDIATE 0x02

/* The verdict on a frame's sequence number (BoardEnd._admit). */
#define ADMIT_NEW 0
#define ADMIT_DUP 1
#define ADMIT_DONE 2 /* refused with a NAK already queued */

#define MOTOR_BACKWARD 0x80
#define MOTOR_RESERVED 0x70
#define MOTOR_SPEED 0x0F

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

/* A motor byte: bit 7 backward, bits 0..3 speed 0..10, bits 4..6 zero. */
static u8 motor_bad(u8 b)
{
    return (u8)((b & MOTOR_RESERVED) || (b & MOTOR_SPEED) > MAX_MOTOR_SPEED);
}

static u8 check_set_motors(const u8 *p, u8 len)
{
    (void)len;
    return (u8)(motor_bad(p[0]) || motor_bad(p[1]) ? NAK_OUT_OF_RANGE : 0);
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

static u8 check_set_watchdog(const u8 *p, u8 len)
{
    u16 ttl = le16(p);
    (void)len;
    return (u8)(ttl < MIN_WATCHDOG_TTL_MS || ttl > MAX_WATCHDOG_TTL_MS ? NAK_OUT_OF_RANGE : 0);
}

/* --- effects (after sequencing; board limits first) ------------------------------------- */

static u8 run_identify_request(const u8 *p, u8 len)
{
    (void)len;
    core.last_seq = (u8)(p[1] - 1); /* the host's next command is next_seq */
    core.synced = 1;
    core.nak_valid = 0;
    command_send_identify();
    return 0;
}

static u8 run_ping(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    return 0;
}

static s8 motor_speed(u8 b)
{
    s8 speed = (s8)(b & MOTOR_SPEED);
    return (s8)(b & MOTOR_BACKWARD ? -speed : speed);
}

static u8 run_set_motors(const u8 *p, u8 len)
{
    s8 left = motor_speed(p[0]);
    s8 right = motor_speed(p[1]);
    (void)len;
    if (core.estop && (left || right))
        return NAK_ESTOP_ACTIVE;
    hal_motors(left, right);
    return 0;
}

static u8 run_set_servo(const u8 *p, u8 len)
{
    (void)len;
    if (p[0] >= BOARD_SERVOS)
        return NAK_OUT_OF_RANGE;
    hal_servo(p[0], p[1]);
    return 0;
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
    return 0;
}

static u8 run_lcd_text(const u8 *p, u8 len)
{
    hal_lcd_text(p[0], p[1], p + 2, (u8)(len - 2));
    return 0;
}

static u8 run_lcd_clear(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    hal_lcd_clear();
    return 0;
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
    core.next_report_ms = core.now;
    return 0;
}

static u8 run_set_watchdog(const u8 *p, u8 len)
{
    (void)len;
    core.ttl_ms = le16(p);
    return 0;
}

static u8 run_emergency_stop(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    core.estop = 1;
    hal_motors(0, 0);
    return 0;
}

static u8 run_release(const u8 *p, u8 len)
{
    (void)p;
    (void)len;
    core.estop = 0;
    return 0;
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

static void send_nak(u8 seq, u8 code)
{
    frame_tx[0] = TYPE_NAK;
    frame_tx[1] = seq;
    frame_tx[2] = code;
    frame_send(3);
}

/* A NAK for a frame that consumed (or re-presented) its sequence number: remembered so that a
   retransmission hears the refusal again rather than an ack. */
static void nak_consumed(u8 seq, u8 code)
{
    core.nak_valid = 1;
    core.nak_seq = seq;
    core.nak_code = code;
    send_nak(seq, code);
}

/* With the stream running the ack rides on the next report; a ping is answered at once. */
static void send_ack(u8 seq, u8 immediate)
{
    if (!immediate && core.period_ms != 0)
        return;
    frame_tx[0] = TYPE_ACK;
    frame_tx[1] = seq;
    frame_send(2);
}

void command_send_identify(void)
{
    u8 *b = frame_tx;
    b[0] = TYPE_IDENTIFY;
    b[1] = PROTOCOL_VERSION;
    b[2] = FIRMWARE_MAJOR;
    b[3] = FIRMWARE_MINOR;
    b[4] = (u8)core.boot_id;
    b[5] = (u8)(core.boot_id >> 8);
    b[6] = core.last_seq;
    b[7] = BOARD_ANALOG_CHANNELS;
    b[8] = BOARD_DIGITAL_INPUTS;
    b[9] = BOARD_DIP_SWITCHES;
    b[10] = BOARD_MOTORS;
    b[11] = BOARD_SERVOS;
    b[12] = BOARD_LEDS;
    b[13] = (u8)core.ttl_ms;
    b[14] = (u8)(core.ttl_ms >> 8);
    b[15] = BOARD_MIN_REPORT_PERIOD_MS;
    b[16] = BOARD_MAX_REPORT_CHANNELS;
    b[17] = BOARD_RX_WINDOW;
    frame_send(18);
}

/* --- dispatch ----------------------------------------------------------------------------- */

/* Judge a sequence number: consume it, call it a duplicate, or refuse it (BoardEnd._admit). */
static u8 admit(u8 seq, u8 unsequenced)
{
    u8 delta;
    if (unsequenced)
        return ADMIT_NEW;
    if (!core.synced) {
        send_nak(seq, NAK_NOT_SYNCED);
        return ADMIT_DONE;
    }
    delta = (u8)(seq - core.last_seq);
    if (delta == 1) {
        core.last_seq = seq;
        return ADMIT_NEW;
    }
    if (delta == 0 || delta >= 128)
        return ADMIT_DUP;
    send_nak(seq, NAK_SEQ_GAP);
    return ADMIT_DONE;
}

void command_frame(void)
{
    const struct command *cmd = 0;
    u8 seq = frame_rx[1];
    const u8 *payload = frame_rx + HOST_HEADER_SIZE;
    u8 len = (u8)(frame_rx_len - HOST_HEADER_SIZE - CRC_SIZE);
    u8 flags = 0;
    u8 code;
    u8 i;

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

    /* Any frame whose CRC passed proves the host is alive, even one refused below. */
    core.last_rx_ms = core.now;
    core.watchdog_hold = 0;

    if (code != 0) {
        core.rx_error = 1;
        if (admit(seq, (u8)(flags & CMD_UNSEQUENCED)) != ADMIT_DONE)
            nak_consumed(seq, code);
        return;
    }
    switch (admit(seq, (u8)(flags & CMD_UNSEQUENCED))) {
    case ADMIT_DONE:
        return;
    case ADMIT_DUP:
        if (core.nak_valid && core.nak_seq == seq)
            send_nak(seq, core.nak_code);
        else
            send_ack(seq, (u8)(flags & CMD_IMMEDIATE));
        return;
    default:
        break;
    }
    code = cmd->run(payload, len);
    if (code != 0)
        nak_consumed(seq, code);
    else if (!(flags & CMD_UNSEQUENCED))
        send_ack(seq, (u8)(flags & CMD_IMMEDIATE));
}
