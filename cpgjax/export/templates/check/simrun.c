/* Host-side harness for cpgjax firmware-check: runs an AVR ELF in libsimavr and,
 * at every falling edge of PB5 (the check firmware raises PB5 around each CPG
 * update), prints the cycles the pin was high and a hex dump of one SRAM block.
 * Reading SRAM directly keeps UART code and its timing out of the measured firmware.
 *
 * usage: simrun FIRMWARE.elf ADDR SIZE MAX_CYCLES
 *   ADDR: data-space address of the block (avr-nm's value minus 0x800000)
 * output: one line per update: "<cycles> <hex bytes of the block>"; exit 0 when the
 * firmware stops (cli; sleep), 3 on a crash, 4 when MAX_CYCLES ran out.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/avr_ioport.h>

static avr_t *avr;
static unsigned long addr, size;
static avr_cycle_count_t rise;
static int risen; /* the pin's first notification may be a fall from reset */

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (value) {
        rise = avr->cycle;
        risen = 1;
        return;
    }
    if (!risen)
        return;
    risen = 0;
    printf("%llu ", (unsigned long long)(avr->cycle - rise));
    for (unsigned long i = 0; i < size; i++)
        printf("%02x", avr->data[addr + i]);
    putchar('\n');
}

int main(int argc, char **argv)
{
    elf_firmware_t fw;
    if (argc != 5) {
        fprintf(stderr, "usage: simrun FIRMWARE.elf ADDR SIZE MAX_CYCLES\n");
        return 2;
    }
    addr = strtoul(argv[2], NULL, 0);
    size = strtoul(argv[3], NULL, 0);
    unsigned long long max_cycles = strtoull(argv[4], NULL, 0);
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw) != 0) {
        fprintf(stderr, "simrun: cannot read %s\n", argv[1]);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr) {
        fprintf(stderr, "simrun: simavr has no atmega328p\n");
        return 2;
    }
    avr_init(avr);
    avr->frequency = 16000000;
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    if (addr + size > avr->ramend + 1UL) {
        fprintf(stderr, "simrun: block outside SRAM\n");
        return 2;
    }
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 5), on_pin, NULL);
    for (;;) {
        int state = avr_run(avr);
        if (state == cpu_Done)
            break;
        if (state == cpu_Crashed) {
            fprintf(stderr, "simrun: firmware crashed at pc 0x%x\n", avr->pc);
            return 3;
        }
        if (avr->cycle > max_cycles) {
            fprintf(stderr, "simrun: no stop after %llu cycles\n", max_cycles);
            return 4;
        }
    }
    fflush(stdout);
    return 0;
}
