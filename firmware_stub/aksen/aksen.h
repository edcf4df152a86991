/* Declarations of the AkSen board library calls the stub uses (the library itself is not public). */
#ifndef AKSEN_H
#define AKSEN_H

#ifdef AKSEN_REAL_LIBRARY
#include <regc515c.h> /* the library's own headers, where it is installed (AKSEN_LIB) */
#include <stub.h>
#else
/* Signatures as observed in public student code for the AkSen board (docs/firmware.md). */
unsigned char analog(unsigned char channel);         /* 0..255, 255 = 5 V */
unsigned char digital_in(unsigned char n);           /* 0 or 1 */
unsigned char dip_pin(unsigned char n);              /* DIP switch 0..3 */
void led(unsigned char n, unsigned char on);
void motor_richtung(unsigned char port, unsigned char dir); /* 0 or 1 */
void motor_pwm(unsigned char port, unsigned char speed);    /* 0..10 */
void servo_arc(unsigned char port, unsigned char angle);
void lcd_cls(void);
void lcd_setxy(unsigned char row, unsigned char column);
void lcd_putchar(char c);
unsigned long akt_time(void); /* ms since reset */
void AksenMain(void);         /* the program's entry point, called by the library */
#endif

#endif
