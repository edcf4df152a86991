/* The hardware interface: all the core needs from a board, one implementation per build. */
#ifndef BOARD_H
#define BOARD_H

#include "types.h" /* u8, s8, u16, u32 */

/* Milliseconds since reset; wraps at 2^32 like akt_time(). */
u32 hal_ms(void);

/* Sensors, read when a report is built. */
u8 hal_analog(u8 channel); /* 0..255, 255 = 5 V */
u8 hal_digital(void);      /* digital inputs 0..7 as bits 0..7 */
u8 hal_dips(void);         /* DIP switches 0..3 as bits 0..3 */

/* Actuators; the core has checked every range before calling. */
void hal_motors(s8 left, s8 right); /* -10..10, negative = backward */
void hal_servo(u8 port, u8 angle);  /* degrees 0..180 */
void hal_led(u8 n, u8 on);
void hal_lcd_clear(void);
void hal_lcd_text(u8 row, u8 column, const u8 *text, u8 len); /* printable ASCII */

/* A number that differs from one reset to the next (Identify.boot_id). */
u16 hal_boot_id(void);

/* UART. get returns 1 and stores a byte when one was received, else 0. put never waits: the
   core starts a frame only when tx_room says the whole frame fits (a byte put into a full
   buffer is dropped, which the core never does); tx_busy is 1 while bytes wait to go out. */
u8 hal_uart_get(u8 *byte);
void hal_uart_put(u8 byte);
u8 hal_uart_tx_room(void); /* bytes the transmit buffer takes now without waiting (up to 255) */
u8 hal_uart_tx_busy(void);

/* The motor watchdog runs in the millisecond interrupt where a build says so
   (CORE_WATCHDOG_IN_ISR, the uCsim build): the core brackets every write of the state it shares
   with it (last_rx_ms, ttl_ms, watchdog_hold) with these, and calls no other hal_ function
   between them. Where the main loop runs the watchdog they do nothing. */
void hal_watchdog_lock(void);
void hal_watchdog_unlock(void);

#endif
