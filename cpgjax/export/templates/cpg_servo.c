/* Timer1 servo driver; see cpg_servo.h. Copied by `cpgjax export`. */
#include "cpg_servo.h"

#include "cpg_gaits.h"

#if defined(__AVR__) && CPG_N_SERVOS > 0

#include <avr/interrupt.h>
#include <avr/io.h>

#define FRAME_TICKS 40000U /* 20 ms at 2 MHz */
#define TICKS_PER_US 2U
/* The compare interrupt fires this early and waits for the edge's exact tick, so
 * that another interrupt running when it is due (Timer0's millis, serial: about
 * 5 us each) delays nothing: without the wait one such delay moved an edge, and a
 * pulse, by up to 5 us (measured in simavr). 16 us of four interrupts per frame is
 * 0.3 % of the CPU. */
#define EARLY_TICKS 32U

static const uint8_t servo_pins[CPG_N_SERVOS] = CPG_SERVO_PINS;
static volatile uint8_t *servo_port[CPG_N_SERVOS];
static uint8_t servo_mask[CPG_N_SERVOS];
static volatile uint16_t servo_ticks[CPG_N_SERVOS];
static volatile int8_t channel = -1; /* -1: the gap at the end of a frame */
static uint16_t edge_at;             /* Timer1 tick of the next edge */
static uint16_t frame_start;
/* Stands in for the falling pin at a frame's first edge, so every edge takes the
 * same instructions and every pulse the same width for the same ticks. */
static volatile uint8_t no_port;

/* Arduino Uno numbering: 0-7 PORTD, 8-13 PORTB, 14-19 (A0-A5) PORTC. */
static void pin_setup(uint8_t k)
{
    const uint8_t pin = servo_pins[k];
    if (pin < 8) {
        servo_port[k] = &PORTD;
        servo_mask[k] = (uint8_t)(1U << pin);
        DDRD |= servo_mask[k];
    } else if (pin < 14) {
        servo_port[k] = &PORTB;
        servo_mask[k] = (uint8_t)(1U << (pin - 8));
        DDRB |= servo_mask[k];
    } else {
        servo_port[k] = &PORTC;
        servo_mask[k] = (uint8_t)(1U << (pin - 14));
        DDRC |= servo_mask[k];
    }
    *servo_port[k] &= (uint8_t)~servo_mask[k];
}

ISR(TIMER1_COMPA_vect)
{
    const int8_t next = (int8_t)(channel + 1);
    const uint16_t at = edge_at;
    volatile uint8_t *const off_port = channel >= 0 ? servo_port[channel] : &no_port;
    volatile uint8_t *const on_port = next < CPG_N_SERVOS ? servo_port[next] : &no_port;
    /* Both new port values first, so the two edges are two stores, 2 cycles apart
     * (nothing else can write a port while this interrupt runs). */
    const uint8_t off_mask = channel >= 0 ? (uint8_t)~servo_mask[channel] : (uint8_t)0xFFU;
    const uint8_t on_mask = next < CPG_N_SERVOS ? servo_mask[next] : (uint8_t)0U;
    const uint8_t off_value = (uint8_t)(*off_port & off_mask);
    const uint8_t on_value = (uint8_t)((on_port == off_port ? off_value : *on_port) | on_mask);
    if ((int16_t)(TCNT1 - at) < 0) {
        /* Wait on the low byte alone (less than 128 ticks away): a 5-cycle loop, so
         * an edge lands within 4 cycles (0.25 us) of its tick. */
        const uint8_t at_low = (uint8_t)at;
        while ((int8_t)(TCNT1L - at_low) < 0) {
        }
    }
    *off_port = off_value;
    *on_port = on_value;
    if (next < CPG_N_SERVOS) {
        if (next == 0)
            frame_start = at;
        edge_at = at + servo_ticks[next];
        channel = next;
    } else {
        edge_at = frame_start + FRAME_TICKS;
        channel = -1;
    }
    OCR1A = edge_at - EARLY_TICKS;
}

void cpg_servo_begin(void)
{
    uint8_t k;
    for (k = 0; k < CPG_N_SERVOS; k++) {
        pin_setup(k);
        /* Keep a pulse written before begin, so the first frame already has it. */
        if (servo_ticks[k] == 0)
            servo_ticks[k] = (uint16_t)(((CPG_SERVO_MIN_US + CPG_SERVO_MAX_US) / 2) * TICKS_PER_US);
    }
    cli();
    TCCR1A = 0;
    TCCR1B = _BV(CS11); /* clk/8: 0.5 us ticks */
    edge_at = TCNT1 + 200U;
    OCR1A = edge_at - EARLY_TICKS;
    TIFR1 = _BV(OCF1A);
    TIMSK1 |= _BV(OCIE1A);
    sei();
}

void cpg_servo_write_us(uint8_t ch, uint16_t us)
{
    uint16_t t;
    if (ch >= CPG_N_SERVOS)
        return;
    if (us < CPG_SERVO_MIN_US)
        us = CPG_SERVO_MIN_US;
    if (us > CPG_SERVO_MAX_US)
        us = CPG_SERVO_MAX_US;
    t = (uint16_t)(us * TICKS_PER_US);
    /* A 16-bit store is two byte writes; the interrupt must not read half of one. */
    cli();
    servo_ticks[ch] = t;
    sei();
}

#else /* host builds, or no servo: nothing to drive */

void cpg_servo_begin(void)
{
}

void cpg_servo_write_us(uint8_t ch, uint16_t us)
{
    (void)ch;
    (void)us;
}

#endif
