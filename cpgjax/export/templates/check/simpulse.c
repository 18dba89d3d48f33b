/* Host-side harness for cpgjax firmware-check: runs a sketch ELF in libsimavr for a
 * number of cycles and prints every pulse on the given pins, to check the servo
 * driver and the degrees-to-microseconds mapping of the real sketch.
 *
 * usage: simpulse FIRMWARE.elf CYCLES PIN...    PIN: port letter and bit, e.g. B1
 * output: one line per pulse: "<pin index> <rise cycle> <width in cycles>".
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/avr_ioport.h>

#define MAX_PINS 8

static avr_t *avr;
static avr_cycle_count_t rise[MAX_PINS];
static int high[MAX_PINS];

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
    int k;
    if (argc < 4 || argc - 3 > MAX_PINS) {
        fprintf(stderr, "usage: simpulse FIRMWARE.elf CYCLES PIN...\n");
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
    for (k = 0; k < argc - 3; k++) {
        const char *pin = argv[3 + k];
        if (strlen(pin) != 2 || pin[0] < 'B' || pin[0] > 'D' || pin[1] < '0' || pin[1] > '7') {
            fprintf(stderr, "simpulse: bad pin %s\n", pin);
            return 2;
        }
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(pin[0]), pin[1] - '0'), on_pin, (void *)(intptr_t)k);
    }
    while (avr->cycle < cycles) {
        int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "simpulse: firmware stopped at cycle %llu\n", (unsigned long long)avr->cycle);
            return 3;
        }
    }
    fflush(stdout);
    return 0;
}
