/* Frames on the wire: the incremental COBS + CRC decoder (three answers) and the encoder. */
#ifndef FRAME_H
#define FRAME_H

#include "config.h" /* MAX_BODY_SIZE */
#include "types.h"  /* u8 */

/* The decoder's three answers, as Klipper's command_find_block and FrameDecoder.feed. */
#define FRAME_MORE 0    /* keep feeding */
#define FRAME_READY 1   /* frame_rx holds a body of frame_rx_len bytes whose CRC matched */
#define FRAME_DROPPED 2 /* garbage, oversize, too short or bad CRC: nothing in it is trusted */

extern u8 frame_rx[MAX_BODY_SIZE];
extern u8 frame_rx_len;
extern u8 frame_tx[MAX_BODY_SIZE]; /* the body to send, filled by the caller */

u8 frame_feed(u8 byte);
void frame_send(u8 len); /* appends the CRC to frame_tx[0..len) and sends it COBS-encoded */

#endif
