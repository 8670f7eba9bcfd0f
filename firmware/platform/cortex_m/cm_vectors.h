/*
 * cm_vectors.h - the interrupt handlers the vector table (cm_startup.c) points at.
 *
 * cm_startup.c owns the table and the reset path; the board's handlers live with the code
 * that owns the device (the image's main file), so the startup file needs no knowledge of the
 * drivers. A handler an image does not define stops in the fault loop (a weak default).
 */
#ifndef CM_VECTORS_H
#define CM_VECTORS_H

void cm_reset_handler(void);
void cm_systick_handler(void);
void cm_uart0_rx_handler(void);
void cm_uart0_tx_handler(void);
void cm_uart1_rx_handler(void);
void cm_uart1_tx_handler(void);
void cm_uart2_rx_handler(void);
void cm_uart2_tx_handler(void);
void cm_timer1_handler(void);
void cm_dualtimer_handler(void);

/* The firmware proper, entered once RAM is set up; never returns. */
void cm_main(void);

#endif /* CM_VECTORS_H */
