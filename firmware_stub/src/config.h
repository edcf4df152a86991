/* What this board is (announced in Identify) and the caps of every buffer: one place for both. */
#ifndef CONFIG_H
#define CONFIG_H

/* Protocol v3 numbers; aksen_bridge/protocol/_constants.py is the reference. */
#define PROTOCOL_VERSION 3
#define MAX_WIRE_FRAME 32 /* COBS(body) + 0x00 */
#define MAX_BODY_SIZE 30  /* header + payload + CRC */
#define CRC_SIZE 2
/* No length byte: COBS delimits a frame and its type fixes the payload's size. */
#define HOST_HEADER_SIZE 2  /* type, seq: sequenced (and unknown) host frames */
#define BOARD_HEADER_SIZE 1 /* type: board frames and unsequenced host frames */
/* SetMotors' deadline is 14 bits of board time, so the setpoint packs into 3 bytes. */
#define DEADLINE_MODULO 16384u
#define MAX_MOTOR_SPEED 10
#define MAX_SERVO_ANGLE 180
#define MAX_SERVO_PORT 7 /* codec limit; the board limit is BOARD_SERVOS */
#define LCD_ROWS 2
#define LCD_COLUMNS 16
#define MAX_ANALOG_CHANNELS 16
#define MIN_REPORT_PERIOD_MS 1
#define MAX_REPORT_PERIOD_MS 60000u
#define DEFAULT_WATCHDOG_TTL_MS 300
#define MIN_WATCHDOG_TTL_MS 50
#define MAX_WATCHDOG_TTL_MS 10000
#define COUNTERS 2        /* edge counters (ConfigureCounters) */
#define COUNTER_MODULO 16 /* each reports its count in one nibble */

/* BoardInfo of the AkSen stub (the defaults of aksen_bridge.protocol.BoardInfo). */
#define FIRMWARE_MAJOR 1
#define FIRMWARE_MINOR 0
#define BOARD_ANALOG_CHANNELS 16
#define BOARD_DIGITAL_INPUTS 8
#define BOARD_DIP_SWITCHES 4
#define BOARD_MOTORS 2
#define BOARD_SERVOS 1
#define BOARD_LEDS 4
#define BOARD_MIN_REPORT_PERIOD_MS MIN_REPORT_PERIOD_MS
#define BOARD_MAX_REPORT_CHANNELS 16
#define BOARD_RX_WINDOW 32 /* the UART receive ring holds this many bytes */

/* The wire size of a board frame with n payload bytes: the type, CRC, the COBS code byte and
   the delimiter (bodies are shorter than 254 bytes, so COBS adds exactly one byte). */
#define BOARD_WIRE_SIZE(n) (BOARD_HEADER_SIZE + (n) + CRC_SIZE + 2)

/* The most one received frame makes the board send at once: Identify, 22 bytes (Nak 9, Ack 6;
   the e-stop's report, at most BOARD_WIRE_SIZE(6 + 16), goes only once it fits, like every
   report). The core takes a frame's delimiter from the receive ring only while the transmit
   ring has this much room, so an answer never waits for space (core.c core_step,
   docs/firmware.md "Sending"). */
#define MAX_REPLY_WIRE BOARD_WIRE_SIZE(17)

/* Where the claw servo goes at power-up (the seed closes the claw: 10 degrees). */
#define POWERUP_SERVO_ANGLE 10

#endif
