/* CRC-16/GENIBUS (poly 0x1021, init 0xFFFF, final XOR 0xFFFF; check 0xD64E) without a table:
   512 bytes of code saved. */
#include "crc16.h"

/* One byte of the CRC; the shift form of the 0x1021 polynomial (no loop over bits). */
u16 crc16_update(u16 crc, u8 byte)
{
    u8 x = (u8)((crc >> 8) ^ byte);
    x ^= (u8)(x >> 4);
    return (u16)((crc << 8) ^ ((u16)x << 12) ^ ((u16)x << 5) ^ x);
}

/* The frame CRC of len bytes: from CRC16_INIT, then the final XOR. */
u16 crc16(const u8 *data, u8 len)
{
    u16 crc = CRC16_INIT;
    while (len--)
        crc = crc16_update(crc, *data++);
    return (u16)(crc ^ CRC16_XOROUT);
}
