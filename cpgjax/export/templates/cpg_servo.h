/* RC-servo pulses on Timer1 for ATmega328P boards, because Debian's arduino
 * package ships no Servo library. Pulses of the CPG_N_SERVOS channels follow each
 * other in a 20 ms frame (Timer1 at 2 MHz, compare A interrupt), like Servo does;
 * Timer0 (millis, micros) is left alone. Copied by `cpgjax export`. */
#ifndef CPGJAX_CPG_SERVO_H
#define CPGJAX_CPG_SERVO_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Pins (CPG_SERVO_PINS) to outputs, all pulses at the middle of the range, Timer1 on. */
void cpg_servo_begin(void);
/* Pulse width of channel ch from the next frame on, microseconds (clamped); may
 * be called before cpg_servo_begin to set the first frame's pulses. */
void cpg_servo_write_us(uint8_t ch, uint16_t us);

#ifdef __cplusplus
}
#endif

#endif /* CPGJAX_CPG_SERVO_H */
