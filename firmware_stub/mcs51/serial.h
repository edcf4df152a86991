/* Interrupt-driven UART rings of the 8051 builds; each board file supplies the baud setup. */
#ifndef SERIAL_H
#define SERIAL_H

#include "../src/types.h" /* u8 */

void serial_init(void);      /* rings empty, mode 1 (8N1), receive and interrupt on */
void serial_baud_init(void); /* board-specific: the baud-rate generator */

/* The file that holds main() must see this prototype, or SDCC emits no vector for it. */
void serial_isr(void) __interrupt(4);

#endif
