/* The damage campaign's fast path: the core's frame decoder fed corrupted frames from stdin.
 *
 * Input: records of  class u8, wire_len u8, wire bytes, body_len u8, body bytes  where body is
 * the frame as it was sent (header, payload, CRC) and wire is what the damage made of it. Each
 * record is fed to frame_feed followed by one 0x00 (the next frame's leading delimiter), so every
 * record starts with the decoder in step. Output, one line per class seen:
 *     class C records N candidates K reached R accepted A
 * candidates: frames the decoder judged; reached: those that got to the CRC check (a CRC or a
 * missing-seq drop, or accepted); accepted: READY with a body other than the one sent.
 */
#include <stdio.h>  /* getchar, printf */
#include <string.h> /* memcmp */

#include "../src/board.h" /* hal_uart_put, hal_uart_tx_room: frame_send's, unused here */
#include "../src/frame.h" /* frame_feed, frame_rx, frame_drop */

#define CLASSES 256

static unsigned long records[CLASSES], candidates[CLASSES], reached[CLASSES], accepted[CLASSES];

/* frame.c's encoder needs a UART; the campaign never sends. */
void hal_uart_put(u8 byte)
{
    (void)byte;
}

u8 hal_uart_tx_room(void)
{
    return 255;
}

static int read_block(u8 *buf, int len)
{
    int i;
    for (i = 0; i < len; i++) {
        int c = getchar();
        if (c == EOF)
            return 0;
        buf[i] = (u8)c;
    }
    return 1;
}

static void feed(u8 cls, u8 byte, const u8 *body, u8 body_len)
{
    u8 answer = frame_feed(byte);
    if (answer == FRAME_MORE)
        return;
    candidates[cls]++;
    if (answer == FRAME_READY) {
        reached[cls]++;
        if (frame_rx_len != body_len || memcmp(frame_rx, body, body_len) != 0)
            accepted[cls]++;
    } else if (frame_drop == DROP_CRC || frame_drop == DROP_NO_SEQ) {
        reached[cls]++;
    }
}

int main(void)
{
    u8 wire[256];
    u8 body[256];
    int c;
    int i;
    while ((c = getchar()) != EOF) {
        u8 cls = (u8)c;
        int wire_len = getchar();
        int body_len;
        if (wire_len == EOF || !read_block(wire, wire_len))
            return 1;
        body_len = getchar();
        if (body_len == EOF || !read_block(body, body_len))
            return 1;
        records[cls]++;
        for (i = 0; i < wire_len; i++)
            feed(cls, wire[i], body, (u8)body_len);
        feed(cls, 0, body, (u8)body_len);
    }
    for (i = 0; i < CLASSES; i++)
        if (records[i] != 0)
            printf("class %d records %lu candidates %lu reached %lu accepted %lu\n", i,
                   records[i], candidates[i], reached[i], accepted[i]);
    return 0;
}
