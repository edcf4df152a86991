/* COBS framing of protocol v3: one received byte at a time in, one whole frame at a time out. */
#include "frame.h"

#include "board.h" /* hal_uart_put */
#include "crc16.h" /* crc16 */

u8 frame_rx[MAX_BODY_SIZE];
u8 frame_rx_len;
u8 frame_drop;
u8 frame_tx[MAX_BODY_SIZE];

/* Decoder state: COBS is undone as the bytes come, so only the decoded body is stored. */
static u8 rx_count;   /* encoded bytes of the current frame */
static u8 rx_block;   /* data bytes still due in the current COBS block */
static u8 rx_code;    /* the current block's code byte (0xFF blocks end without a zero) */
static u8 rx_discard; /* an oversize frame is being skipped up to the next delimiter */

/* Forget the frame being collected (frame_rx keeps the last one until the next begins). */
static void rx_reset(void)
{
    rx_count = 0;
    rx_block = 0;
}

/* A structural error: the frame is dropped whole and never answered. */
static u8 drop(u8 why)
{
    frame_drop = why;
    return FRAME_DROPPED;
}

/* An unknown type is read as sequenced, so its NAK names the seq it came with. The mask of
   unsequenced types is made from commands.def by the compiler (every type there is below 16):
   the table stays the one place that says which types carry a seq, and the decoder links
   without command.c (the damage campaign's build). */
#define COMMAND(type, name, min_len, max_len, flags, check, run) \
    | ((flags) & CMD_UNSEQUENCED ? 1u << (type) : 0u)
u8 frame_sequenced(u8 type)
{
    u16 unsequenced = 0u
#include "commands.def"
        ;
    return (u8)(type >= 16 || !(unsequenced >> type & 1));
}
#undef COMMAND

/* A delimiter arrived: judge the collected frame, in the order of docs/protocol.md 2.1. */
static u8 rx_end(void)
{
    u8 len = frame_rx_len;
    u8 broken = rx_block; /* a code byte that points past the frame end */
    u16 crc;

    if (rx_discard) {
        rx_discard = 0; /* back in step; the oversize error was already counted */
        rx_reset();
        return FRAME_MORE;
    }
    if (rx_count == 0)
        return FRAME_MORE; /* an idle or resynchronising delimiter, not a frame */
    rx_reset();
    if (broken)
        return drop(DROP_GARBAGE);
    if (len < BOARD_HEADER_SIZE + CRC_SIZE)
        return drop(DROP_SHORT);
    crc = crc16(frame_rx, (u8)(len - CRC_SIZE));
    if (frame_rx[len - 2] != (u8)(crc >> 8) || frame_rx[len - 1] != (u8)crc)
        return drop(DROP_CRC);
    /* After the CRC: a frame that needs a seq and has none cannot be NAKed by it. */
    if (len < HOST_HEADER_SIZE + CRC_SIZE && frame_sequenced(frame_rx[0]))
        return drop(DROP_NO_SEQ);
    return FRAME_READY;
}

/* Feed one received byte. */
u8 frame_feed(u8 byte)
{
    if (byte == 0)
        return rx_end();
    if (rx_discard)
        return FRAME_MORE;
    if (rx_count == MAX_WIRE_FRAME - 1) {
        /* No delimiter within a frame's length: drop it whole, as the reference does. */
        rx_reset();
        rx_discard = 1;
        return drop(DROP_OVERSIZE);
    }
    if (rx_count == 0)
        frame_rx_len = 0;
    /* At most MAX_WIRE_FRAME - 1 encoded bytes give at most MAX_BODY_SIZE decoded ones. */
    if (rx_count++ != 0 && rx_block == 0 && rx_code != 0xFF)
        frame_rx[frame_rx_len++] = 0; /* a block boundary stands for a zero byte */
    if (rx_block == 0) {
        rx_code = byte;
        rx_block = (u8)(byte - 1);
    } else {
        frame_rx[frame_rx_len++] = byte;
        rx_block--;
    }
    return FRAME_MORE;
}

/* Put the header before frame_tx's payload and the CRC (big-endian) after it, and send it
   COBS-encoded with the 0x00 delimiter: BOARD_WIRE_SIZE(payload_len) bytes. The caller has made
   sure the transmit ring has room for all of them, so no hal_uart_put waits. */
void frame_send(u8 type, u8 payload_len)
{
    u8 len = (u8)(BOARD_HEADER_SIZE + payload_len);
    u16 crc;
    u8 start = 0;
    u8 end;

    frame_tx[0] = type;
    crc = crc16(frame_tx, len);
    frame_tx[len++] = (u8)(crc >> 8);
    frame_tx[len++] = (u8)crc;
    for (;;) {
        /* Bodies are shorter than 254 bytes, so every block ends at a zero or at the end. */
        for (end = start; end < len && frame_tx[end] != 0; end++)
            ;
        hal_uart_put((u8)(end - start + 1));
        while (start < end)
            hal_uart_put(frame_tx[start++]);
        if (end >= len)
            break;
        start = (u8)(end + 1);
    }
    hal_uart_put(0);
}
