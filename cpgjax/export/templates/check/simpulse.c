/* Host-side harness for cpgjax firmware-check: runs a sketch ELF in libsimavr for a
 * number of cycles and prints every pulse on the given pins, to check the servo
 * driver and the degrees-to-microseconds mapping of the real sketch.
 *
 * usage: simpulse FIRMWARE.elf CYCLES PIN... [@ADDR:SIZE...] [%CHANNEL:MILLIVOLTS] [^CYCLE:HEXBYTES]
 *   PIN: port letter and bit, e.g. B1; ADDR:SIZE: an SRAM range to watch (data
 *   address, as avr-nm prints it less 0x800000), e.g. the sketch's step clock;
 *   CHANNEL:MILLIVOLTS: a constant voltage on ADC channel 0..7 (AVCC = AREF = 5 V),
 *   e.g. a potentiometer's wiper; CYCLE:HEXBYTES: bytes (up to 8) sent to UART0 once
 *   the run reaches that cycle, e.g. a serial command.
 * output: one line per pulse: "<pin index> <rise cycle> <width in cycles>", and
 * one line per change of a watched range: "m <range index> <cycle> <hex bytes>".
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/avr_ioport.h>
#include <simavr/avr_adc.h>
#include <simavr/avr_uart.h>

#define MAX_PINS 8
#define MAX_WATCH 4
#define MAX_WATCH_BYTES 16

static avr_t *avr;
static avr_cycle_count_t rise[MAX_PINS];
static int high[MAX_PINS];
static unsigned watch_addr[MAX_WATCH], watch_size[MAX_WATCH];
static uint8_t watch_seen[MAX_WATCH][MAX_WATCH_BYTES];
static int n_watch;

/* Polled after every instruction: simavr has no write hook for plain SRAM. */
static void poll_watches(void)
{
    int w;
    unsigned b;
    for (w = 0; w < n_watch; w++) {
        const uint8_t *now = avr->data + watch_addr[w];
        if (memcmp(now, watch_seen[w], watch_size[w]) != 0) {
            memcpy(watch_seen[w], now, watch_size[w]);
            printf("m %d %llu ", w, (unsigned long long)avr->cycle);
            for (b = 0; b < watch_size[w]; b++)
                printf("%02x", now[b]);
            putchar('\n');
        }
    }
}

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
    const int k = (int)(intptr_t)param;
    (void)irq;
    if (value && !high[k]) {
        rise[k] = avr->cycle;
        high[k] = 1;
    } else if (!value && high[k]) {
        high[k] = 0;
        printf("%d %llu %llu\n", k, (unsigned long long)rise[k], (unsigned long long)(avr->cycle - rise[k]));
    }
}

int main(int argc, char **argv)
{
    elf_firmware_t fw;
    int k, n_pins;
    unsigned long long send_at = 0;
    unsigned char send[8];
    unsigned n_send = 0;
    for (n_pins = 0; 3 + n_pins < argc && argv[3 + n_pins][0] != '@' && argv[3 + n_pins][0] != '%' && argv[3 + n_pins][0] != '^';
         n_pins++) {
    }
    if (argc < 4 || n_pins > MAX_PINS || argc - 3 - n_pins > MAX_WATCH + 2) {
        fprintf(stderr, "usage: simpulse FIRMWARE.elf CYCLES PIN... [@ADDR:SIZE...]\n");
        return 2;
    }
    unsigned long long cycles = strtoull(argv[2], NULL, 0);
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw) != 0) {
        fprintf(stderr, "simpulse: cannot read %s\n", argv[1]);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr) {
        fprintf(stderr, "simpulse: simavr has no atmega328p\n");
        return 2;
    }
    avr_init(avr);
    avr->frequency = 16000000;
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    for (k = 0; k < n_pins; k++) {
        const char *pin = argv[3 + k];
        if (strlen(pin) != 2 || pin[0] < 'B' || pin[0] > 'D' || pin[1] < '0' || pin[1] > '7') {
            fprintf(stderr, "simpulse: bad pin %s\n", pin);
            return 2;
        }
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(pin[0]), pin[1] - '0'), on_pin, (void *)(intptr_t)k);
    }
    for (k = 3 + n_pins; k < argc; k++) {
        unsigned addr, size;
        if (argv[k][0] == '^') {
            const char *hex = strchr(argv[k], ':');
            if (sscanf(argv[k], "^%llu:", &send_at) != 1 || !hex || strlen(hex + 1) % 2 || strlen(hex + 1) > 16) {
                fprintf(stderr, "simpulse: bad UART input %s\n", argv[k]);
                return 2;
            }
            for (n_send = 0; hex[1 + 2 * n_send]; n_send++) {
                unsigned b;
                sscanf(hex + 1 + 2 * n_send, "%2x", &b);
                send[n_send] = (unsigned char)b;
            }
            continue;
        }
        if (argv[k][0] == '%') {
            unsigned ch, mv;
            if (sscanf(argv[k], "%%%u:%u", &ch, &mv) != 2 || ch > 7 || mv > 5000) {
                fprintf(stderr, "simpulse: bad ADC input %s\n", argv[k]);
                return 2;
            }
            avr->vcc = avr->avcc = avr->aref = 5000;
            avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ch), mv);
            continue;
        }
        if (n_watch >= MAX_WATCH || sscanf(argv[k], "@%u:%u", &addr, &size) != 2 || size < 1 || size > MAX_WATCH_BYTES
            || addr + size > avr->ramend + 1U) {
            fprintf(stderr, "simpulse: bad watch %s\n", argv[k]);
            return 2;
        }
        watch_addr[n_watch] = addr;
        watch_size[n_watch] = size;
        memcpy(watch_seen[n_watch], avr->data + addr, size);
        n_watch++;
    }
    while (avr->cycle < cycles) {
        int state = avr_run(avr);
        if (n_watch)
            poll_watches();
        if (n_send && avr->cycle >= send_at) {
            unsigned b;
            for (b = 0; b < n_send; b++)
                avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT), send[b]);
            n_send = 0;
        }
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "simpulse: firmware stopped at cycle %llu\n", (unsigned long long)avr->cycle);
            return 3;
        }
    }
    fflush(stdout);
    return 0;
}
