/* startup_cm4f.c - reset path for a Cortex-M4F (QEMU mps2-an386), the project's own.
 *
 * Reset_Handler: FPU on -> .data copied -> .bss zeroed -> semihosting console
 * opened (only if newlib's rdimon is linked) -> static constructors ->
 * main() -> exit through semihosting with main's return value. Every fault
 * also leaves through semihosting (exit code 0x80 | exception number), so an
 * emulator run ends with a status instead of spinning until a timeout.
 *
 * Written in C because C++ may not call main(). No FP instruction may run
 * before the FPU is enabled, so nothing here touches float.
 */
#include <stdint.h>

/* Provided by mps2_an386.ld. */
extern uint32_t __data_load__[], __data_start__[], __data_end__[];
extern uint32_t __bss_start__[], __bss_end__[];
extern uint32_t __stack_top__[];
extern void (*__preinit_array_start[])(void);
extern void (*__preinit_array_end[])(void);
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);

int main(void);
/* newlib's librdimon opens ":tt" for stdin/stdout/stderr here (its own crt0,
 * which we replace, would call it). Weak: size probes link without rdimon. */
void initialise_monitor_handles(void) __attribute__((weak));

void Reset_Handler(void) __attribute__((noreturn));
void flexctl_semihost_exit(int code) __attribute__((noreturn));
static void fault_handler(void) __attribute__((noreturn));

/* Semihosting request: BKPT 0xAB with the operation in r0 and its argument in
 * r1 (ARM "Semihosting for AArch32 and AArch64", v2). */
static int semihost(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

enum {
  kSysExit = 0x18,          /* angel_SWIReason_ReportException */
  kSysExitExtended = 0x20,  /* semihosting v2: ReportException with a subcode */
};
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u
#define ADP_STOPPED_RUNTIME_ERROR 0x20023u

/* The AArch32 SYS_EXIT carries only "exited normally" or "error"; the exit
 * code itself needs SYS_EXIT_EXTENDED (QEMU implements it). A debugger that
 * lacks it returns, and the plain call still tells 0 from non-0. */
void flexctl_semihost_exit(int code) {
  if (code != 0) {
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code};
    (void)semihost(kSysExitExtended, block);
    (void)semihost(kSysExit, (const void*)ADP_STOPPED_RUNTIME_ERROR);
  } else {
    (void)semihost(kSysExit, (const void*)ADP_STOPPED_APPLICATION_EXIT);
  }
  for (;;) __asm__ volatile("wfi"); /* no debugger attached */
}

void Reset_Handler(void) {
  /* CPACR (0xE000ED88): full access to CP10/CP11, the FPU. Without this the
   * first VFP instruction is a UsageFault (NOCP). DSB/ISB make it take effect
   * before the next instruction. */
  volatile uint32_t* const cpacr = (volatile uint32_t*)0xE000ED88u;
  *cpacr |= (0xFu << 20);
  __asm__ volatile("dsb\n\tisb" ::: "memory");

  for (uint32_t *src = __data_load__, *dst = __data_start__; dst < __data_end__;) *dst++ = *src++;
  for (uint32_t* dst = __bss_start__; dst < __bss_end__;) *dst++ = 0u;

  if (initialise_monitor_handles) initialise_monitor_handles();

  /* Static constructors (Eigen members of the static controllers have
   * non-constexpr constructors). Our own loop: no crti/_init needed. */
  for (void (**f)(void) = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (void (**f)(void) = __init_array_start; f < __init_array_end; ++f) (*f)();

  flexctl_semihost_exit(main());
}

static void fault_handler(void) {
  uint32_t ipsr;
  __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
  flexctl_semihost_exit((int)(0x80u | (ipsr & 0x7Fu)));
}

/* Cortex-M vector table: initial SP, then the system exceptions. QEMU (like
 * the core) reads SP and PC from address 0 (VTOR reset value). No peripheral
 * interrupts are enabled, so the table stops after SysTick. */
typedef void (*vector_t)(void);
__attribute__((section(".vectors"), used)) const vector_t flexctl_vectors[16] = {
    (vector_t)__stack_top__, /* 0: initial main stack pointer */
    Reset_Handler,           /* 1: reset */
    fault_handler,           /* 2: NMI */
    fault_handler,           /* 3: HardFault */
    fault_handler,           /* 4: MemManage */
    fault_handler,           /* 5: BusFault */
    fault_handler,           /* 6: UsageFault */
    0, 0, 0, 0,              /* 7-10: reserved */
    fault_handler,           /* 11: SVCall */
    fault_handler,           /* 12: DebugMonitor */
    0,                       /* 13: reserved */
    fault_handler,           /* 14: PendSV */
    fault_handler,           /* 15: SysTick */
};
