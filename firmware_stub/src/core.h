/* The protocol core: sequencing, acks, watchdog, e-stop and report schedule; no hardware. */
#ifndef CORE_H
#define CORE_H

#include "config.h" /* COUNTERS */
#include "types.h"  /* u8, u16, u32 */

/* NAK codes (aksen_bridge/protocol/_constants.py NakCode). */
#define NAK_UNKNOWN_TYPE 1
#define NAK_BAD_LENGTH 2
#define NAK_OUT_OF_RANGE 3
#define NAK_SEQ_GAP 4
#define NAK_ESTOP_ACTIVE 5
#define NAK_NOT_SYNCED 6

/* Board frame types (BoardType). */
#define TYPE_IDENTIFY 0x80
#define TYPE_REPORT 0x81
#define TYPE_ACK 0x82
#define TYPE_NAK 0x83

/* What BoardEnd keeps; one instance, shared by command.c and core.c. The volatile fields are
   also read (and watchdog_hold set) by the watchdog, which may run in the ms interrupt. */
struct core_state {
    u32 now;                 /* board time of the main-loop pass being run */
    volatile u32 last_rx_ms; /* the last applied frame: feeds the watchdog */
    u32 next_report_ms;      /* when the next report is due */
    u32 motor_deadline_until; /* when motor_deadline passes (then it is forgotten) */
    u16 boot_id;
    volatile u16 ttl_ms;     /* watchdog time-to-live */
    u16 period_ms;           /* report period, 0 = no stream */
    u16 channels;            /* analog channels in the report, bit mask */
    u16 motor_deadline;      /* the deadline of the last SetMotors taken, mod DEADLINE_MODULO */
    u8 channel_count;        /* how many bits channels has set */
    u8 synced;               /* an IdentifyRequest has set last_seq */
    u8 last_seq;             /* the last sequence number consumed */
    u8 motor_deadline_valid; /* motor_deadline holds one; cleared by an IdentifyRequest and
                                once it has passed */
    u8 estop;                /* e-stop hold: nonzero SetMotors ignored */
    volatile u8 watchdog_hold; /* the watchdog stopped the motors; cleared by the next feed */
    u8 rx_error;             /* a frame was dropped or refused since the last report */
    u8 stale;                /* a SetMotors came after its deadline since the last report */
    u8 report_asap;          /* an EmergencyStop wants its report in this pass */
    u8 held;                 /* a delimiter waits in the core for transmit room */
    /* Edge counters (ConfigureCounters): counter i counts when any channel of counter_mask[i]
       rises above counter_on[i], and re-arms once all are below counter_off[i]. */
    u16 counter_mask[COUNTERS];
    u8 counter_on[COUNTERS];
    u8 counter_off[COUNTERS];
    u8 counts;               /* counter 0 in bits 0..3, counter 1 in bits 4..7 (mod 16) */
    u8 armed;                /* bit i: counter i has seen all its channels below off */
};

extern struct core_state core;

void core_boot(void);           /* reset the state and send the unasked Identify */
void core_rx(u8 byte, u32 now); /* one received byte */
void core_poll(u32 now);        /* watchdog (unless in the interrupt) and report schedule */
void core_step(void);           /* one main-loop pass: received bytes while answers fit, then poll */
void core_watchdog(u32 now);    /* stop the motors once no frame fed the watchdog for its TTL */
void core_count(void);          /* run the edge counters over the sensors' readings now */

/* command.c */
void command_frame(void);       /* a frame with a good CRC (and seq byte if due) is in frame_rx */
void command_send_identify(void);
void command_forget_passed_deadline(void); /* the last motor deadline orders nothing once passed */

#endif
