/* CRC-16/CCITT-FALSE, the frame check of protocol v1. */
#ifndef CRC16_H
#define CRC16_H

#include "types.h" /* u8, u16 */

#define CRC16_INIT 0xFFFFu

u16 crc16_update(u16 crc, u8 byte);
u16 crc16(const u8 *data, u8 len);

#endif
