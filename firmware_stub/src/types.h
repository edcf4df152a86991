/* Fixed-width integer names that mean the same width under SDCC (mcs51) and gcc (Linux). */
#ifndef TYPES_H
#define TYPES_H

typedef unsigned char u8;
typedef signed char s8;
typedef unsigned short u16;
typedef short s16;
#if defined(__SDCC)
typedef unsigned long u32; /* 32 bits on mcs51, like akt_time()'s result */
typedef long s32;
#else
typedef unsigned int u32; /* unsigned long is 64 bits on LP64 Linux: keep the 8051's wrap */
typedef int s32;
#endif

#endif
