/* Frames on the wire: the incremental COBS + CRC decoder (three answers) and the encoder. */
#ifndef FRAME_H
#define FRAME_H

#include "config.h" /* MAX_BODY_SIZE */
#include "types.h"  /* u8 */

/* The decoder's three answers, as Klipper's command_find_block and FrameDecoder.feed. */
#define FRAME_MORE 0    /* keep feeding */
#define FRAME_READY 1   /* frame_rx holds a body of frame_rx_len bytes: its CRC agrees, and a
                           sequenced or unknown type has its seq byte */
#define FRAME_DROPPED 2 /* structurally bad (frame_drop says why): nothing in it is trusted */

/* Why the last FRAME_DROPPED frame was dropped, in the order the checks run (docs/protocol.md). */
#define DROP_OVERSIZE 1 /* 31 bytes and no delimiter */
#define DROP_GARBAGE 2  /* not valid COBS */
#define DROP_SHORT 3    /* body shorter than type + CRC */
#define DROP_CRC 4      /* CRC mismatch */
#define DROP_NO_SEQ 5   /* a sequenced or unknown type without its seq byte: nothing to NAK */

/* Command flags (commands.def). The decoder reads CMD_UNSEQUENCED too: it decides whether a
   frame's second byte is a seq. */
#define CMD_UNSEQUENCED 0x01 /* header: type only */
#define CMD_IMMEDIATE 0x02

extern u8 frame_rx[MAX_BODY_SIZE];
extern u8 frame_rx_len;
extern u8 frame_drop;
extern u8 frame_tx[MAX_BODY_SIZE]; /* payload from frame_tx[BOARD_HEADER_SIZE], filled by the caller */

u8 frame_feed(u8 byte);
u8 frame_sequenced(u8 type); /* the host frame's header is type, seq (else type alone) */
void frame_send(u8 type, u8 payload_len); /* header + CRC around frame_tx's payload, COBS, 0x00 */

#endif
