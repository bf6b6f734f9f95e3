/* Reset for the C example on a Cortex-M4F: the vector table, then the FPU
 * on (CPACR, before any floating-point instruction) and newlib's crt0. */
extern void _start(void);
extern char __stack[];

void reset_handler(void) {
    *(volatile unsigned *)0xE000ED88 |= 0xFu << 20; /* CP10, CP11: full access */
    __asm__ volatile("dsb\n isb");
    _start();
}

/* Any fault stops the run: QEMU then times out rather than printing wrong commands. */
static void fault(void) { for (;;) {} }

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))__stack, reset_handler, fault, fault, fault, fault, fault, 0, 0, 0, 0, fault, fault, 0, fault, fault,
};
