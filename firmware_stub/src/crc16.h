/* CRC-16/GENIBUS (CCITT-FALSE with a final XOR), the frame check of protocols v2 and v3. */
#ifndef CRC16_H
#define CRC16_H

#include "types.h" /* u8, u16 */

#define CRC16_INIT 0xFFFFu
#define CRC16_XOROUT 0xFFFFu /* the residue of a good frame is then not 0: appended zeros fail */

u16 crc16_update(u16 crc, u8 byte);
u16 crc16(const u8 *data, u8 len); /* from CRC16_INIT, with CRC16_XOROUT applied */

#endif
