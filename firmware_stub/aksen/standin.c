/* Empty stand-ins of the AkSen library, linked only to prove the stub links and to size it. */
#include "aksen.h"           /* the declarations the stand-ins must match */
#include "../mcs51/serial.h" /* serial_isr: its vector is emitted in the file holding main */

unsigned char analog(unsigned char channel) { (void)channel; return 0; }
unsigned char digital_in(unsigned char n) { (void)n; return 0; }
unsigned char dip_pin(unsigned char n) { (void)n; return 0; }
void led(unsigned char n, unsigned char on) { (void)n; (void)on; }
void motor_richtung(unsigned char port, unsigned char dir) { (void)port; (void)dir; }
void motor_pwm(unsigned char port, unsigned char speed) { (void)port; (void)speed; }
void servo_arc(unsigned char port, unsigned char angle) { (void)port; (void)angle; }
void lcd_cls(void) {}
void lcd_setxy(unsigned char row, unsigned char column) { (void)row; (void)column; }
void lcd_putchar(char c) { (void)c; }
unsigned long akt_time(void) { return 0; }

/* The real library's main initialises the board and calls AksenMain; this one only calls it. */
void main(void)
{
    AksenMain();
}
