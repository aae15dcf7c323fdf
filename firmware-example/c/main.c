/* lense-core from C on a Cortex-M4F with an STM32F407VG's budget (lense.ld: 1 MiB flash,
 * 128 KiB RAM), under QEMU (mps2-an386) with semihosting, through the C ABI (lense.h) and
 * the staticlib built for thumbv7em-none-eabihf.
 *
 * What the Rust firmware (../src/main.rs) does, in C: the 21 embedded views (read in place
 * from flash) teach an agent four views per category; its answers for the nine held-out
 * views must be data/host_answers.txt's (what `lense recognize` answers on the host); the
 * descriptors lense_esf/lense_good/lense_vfh give must be what the agent stored; its saved
 * image must be byte for byte data/host_taught_f32.lense; a fresh agent loads the host-taught
 * image from flash and must answer as the host does; a corrupted image must be refused.
 * Every check is printed; the exit code (semihosting SYS_EXIT) is 0 only if all passed. A
 * fault exits non-zero; a hang is killed by run.sh's timeout. With -DLENSE_FAIL_CHECK one
 * check expects a wrong answer, so the run must exit non-zero. */
#include "lense.h"
#include "views.h"

#include <errno.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#define TAUGHT 4
#define STACK_MARGIN 1024
#define PAINT 0xDEADBEEFu

/* Semihosting (ARM DUI 0471): operation in r0, argument block in r1, `bkpt 0xab`. */
static int semihost(int op, const void *arg) {
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
#define SYS_WRITE0 0x04
#define SYS_EXIT 0x18
#define ADP_STOPPED_APPLICATION_EXIT 0x20026 /* QEMU exits 0 */
#define ADP_STOPPED_RUN_TIME_ERROR 0x20023   /* QEMU exits 1 */

__attribute__((noreturn)) static void semihost_exit(int passed) {
    semihost(SYS_EXIT, (const void *)(passed ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUN_TIME_ERROR));
    for (;;) __asm__ volatile("wfi");
}

__attribute__((format(printf, 1, 2))) static void say(const char *fmt, ...) {
    static char line[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    semihost(SYS_WRITE0, line);
}

static int all = 1;
static void check(const char *what, int passed) {
    say("[%s] %s\n", passed ? "ok" : "FAIL", what);
    all &= passed;
}

/* RAM: the agent's working memory. STORE (flash on the part): its instances and the saved
 * image, never in RAM. */
static uint8_t memory[LENSE_AGENT_BYTES] __attribute__((aligned(8)));
static float store[LENSE_STORE_FLOATS] __attribute__((section(".store")));
static uint8_t saved[96 * 1024] __attribute__((section(".store"), aligned(4)));
static float desc[LENSE_ESF_LEN];

/* Linker symbols (lense.ld). */
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _stack_top;

/* Stack painting: every free word between the statics and the stack pointer gets PAINT at
 * start; the lowest word no longer painted at the end is the stack's high-water mark. */
static void paint_stack(void) {
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (volatile uint32_t *p = &_ebss; (uint32_t)p < sp - 64; p++) *p = PAINT;
}
static uint32_t stack_low(void) {
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    volatile uint32_t *p = &_ebss;
    while ((uint32_t)p < sp && *p == PAINT) p++;
    return (uint32_t)p;
}

static int held_out(int i) { return i % PER_CATEGORY >= TAUGHT; }

/* Recognises every view listed in HOST_ANSWERS (`<index> <category>` lines) and checks the
 * answers are the host's; returns 1 when all are and there were nine. */
static int answers_as_host(lense_agent *agent, const char *who, int fail_first) {
    const char *p = HOST_ANSWERS;
    int compared = 0, same = 1;
    while (*p) {
        int index = 0, digits = 0;
        while (*p >= '0' && *p <= '9') { index = 10 * index + (*p++ - '0'); digits++; }
        char host[LENSE_NAME_BYTES + 1];
        size_t k = 0;
        if (*p == ' ') p++; else digits = 0;
        while (*p && *p != '\n' && k < LENSE_NAME_BYTES) host[k++] = *p++;
        host[k] = 0;
        if (*p == '\n') p++;
        if (!digits || k == 0 || index >= VIEW_COUNT || !held_out(index)) {
            say("FAIL: host_answers.txt: expected `<held-out view index> <category>`\n");
            return 0;
        }
        if (fail_first && compared == 0) strcpy(host, "not-a-bowl");
        const struct view *v = &VIEWS[index];
        char label[LENSE_NAME_BYTES + 1];
        uint32_t votes = 0;
        int rc = lense_recognize(agent, v->points, v->n, label, sizeof label, &votes);
        if (rc != LENSE_OK) strcpy(label, "(error)");
        say("  %s, held-out view %d (%u points): %s (votes %lu; host: %s)\n", who, index,
            (unsigned)v->n, label, (unsigned long)votes, host);
        same &= rc == LENSE_OK && strcmp(label, host) == 0;
        compared++;
    }
    return same && compared == VIEW_COUNT / PER_CATEGORY * (PER_CATEGORY - TAUGHT);
}

int main(void) {
    paint_stack();
    lense_agent *agent = NULL;
    size_t size = lense_agent_size();
    say("lense C firmware: agent memory %u B (exact need %u B), store %u floats\n",
        (unsigned)sizeof memory, (unsigned)size, (unsigned)LENSE_STORE_FLOATS);
    check("init refuses too little memory", lense_agent_init(memory, size / 2, store, LENSE_STORE_FLOATS, &agent) == LENSE_E_BUFFER);
    check("init over the static memory and the STORE", lense_agent_init(memory, sizeof memory, store, LENSE_STORE_FLOATS, &agent) == LENSE_OK);

    int taught = 1;
    for (int i = 0; i < VIEW_COUNT; i++)
        if (!held_out(i)) taught &= lense_teach(agent, VIEWS[i].category, VIEWS[i].points, VIEWS[i].n) == LENSE_OK;
    check("taught 3 categories x 4 views with ESF, GOOD and VFH", taught);

    /* The first view taught (bowl_0) is each member's first instance in the store. */
    const struct view *v0 = &VIEWS[0];
    const float *good0 = store + LENSE_CAPACITY * LENSE_ESF_LEN, *vfh0 = good0 + LENSE_CAPACITY * LENSE_GOOD_LEN;
    check("ESF of a view on the device is what the agent stored",
          lense_esf(agent, v0->points, v0->n, desc, LENSE_ESF_LEN) == LENSE_ESF_LEN && memcmp(desc, store, sizeof(float) * LENSE_ESF_LEN) == 0);
    check("GOOD of a view on the device is what the agent stored",
          lense_good(agent, v0->points, v0->n, desc, LENSE_ESF_LEN) == LENSE_GOOD_LEN && memcmp(desc, good0, sizeof(float) * LENSE_GOOD_LEN) == 0);
    check("VFH of a view on the device is what the agent stored",
          lense_vfh(agent, v0->points, v0->n, desc, LENSE_ESF_LEN) == LENSE_VFH_LEN && memcmp(desc, vfh0, sizeof(float) * LENSE_VFH_LEN) == 0);
    check("a descriptor buffer one float short is refused", lense_vfh(agent, v0->points, v0->n, desc, LENSE_VFH_LEN - 1) == LENSE_E_BUFFER);

#ifdef LENSE_FAIL_CHECK
    int fail_first = 1;
#else
    int fail_first = 0;
#endif
    check("every held-out view answered as the host answers", answers_as_host(agent, "taught here", fail_first));

    size_t written = 0;
    check("saved into STORE", lense_save(agent, saved, sizeof saved, &written) == LENSE_OK);
    say("  saved agent: %u bytes (in STORE)\n", (unsigned)written);
    check("the agent saved here is byte for byte the image taught on the host",
          written == HOST_TAUGHT_LEN && memcmp(saved, HOST_TAUGHT, written) == 0);

    /* A fresh agent in the same memory and store loads the host's image from flash. */
    check("a fresh agent", lense_agent_init(memory, sizeof memory, store, LENSE_STORE_FLOATS, &agent) == LENSE_OK);
    check("loads the host-taught image from flash", lense_load(agent, HOST_TAUGHT, HOST_TAUGHT_LEN) == LENSE_OK);
    check("the host-taught agent answers every held-out view as the host does", answers_as_host(agent, "host-taught", 0));
    saved[40] ^= 1;
    check("a corrupted image is refused", lense_load(agent, saved, written) == LENSE_E_IMAGE);

    uint32_t flash = (uint32_t)&_sidata + ((uint32_t)&_edata - (uint32_t)&_sdata);
    uint32_t statics = (uint32_t)&_ebss - 0x20000000u, low = stack_low();
    uint32_t peak = (uint32_t)&_stack_top - low;
    say("  budget: flash %lu of %u B (program and views), STORE %u of %u B, static RAM %lu B, peak stack %lu B, RAM %lu of %u B\n",
        (unsigned long)flash, 768u * 1024, (unsigned)(sizeof store + sizeof saved), 256u * 1024,
        (unsigned long)statics, (unsigned long)peak, (unsigned long)(statics + peak), 128u * 1024);
    check("the stack stayed clear of the statics", low - (uint32_t)&_ebss >= STACK_MARGIN);
    say("%s\n", all ? "all checks passed" : "SOME CHECKS FAILED");
    semihost_exit(all);
}

/* Start-up: .data from flash, .bss zeroed, the FPU on (lense-core is built for
 * thumbv7em-none-eabihf, hard float), then main. Written so that no floating-point
 * instruction runs before CPACR enables CP10 and CP11. */
void reset_handler(void) {
    uint32_t *src = &_sidata;
    for (uint32_t *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
    for (uint32_t *dst = &_sbss; dst < &_ebss;) *dst++ = 0;
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= 0xFu << 20;
    __asm__ volatile("dsb\n isb" ::: "memory");
    main();
    semihost_exit(0);
}

/* No heap: newlib's printf links malloc (for asprintf, unused here); every sbrk fails, so
 * nothing can take memory beyond the statics and the stack. */
void *_sbrk(ptrdiff_t increment) {
    (void)increment;
    errno = ENOMEM;
    return (void *)-1;
}

/* A fault or unexpected interrupt ends the run with a failure instead of hanging. */
static void fault_handler(void) {
    semihost(SYS_WRITE0, "FAIL: fault\n");
    semihost_exit(0);
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&_stack_top), reset_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, fault_handler, 0, 0, 0, 0, fault_handler,
    fault_handler, 0, fault_handler, fault_handler,
};
