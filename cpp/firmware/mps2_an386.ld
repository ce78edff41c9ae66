/* mps2_an386.ld - memory layout for QEMU's mps2-an386 (Cortex-M4F), the project's own.
 *
 * Memory map checked on QEMU 7.2 with "info mtree" (and hw/arm/mps2.c):
 *   0x00000000-0x003fffff  ZBT SSRAM1, 4 MiB (mirrored at 0x00400000); QEMU
 *                          loads the ELF here and the core fetches SP/PC from
 *                          the vector table at 0. Called FLASH below: on the
 *                          board the MCC preloads it, we treat it as read-only.
 *   0x20000000-0x203fffff  ZBT SSRAM2&3, 4 MiB: data, bss, heap, stack.
 *
 * RAM: .data | .bss | heap (newlib _sbrk, from `end` upward) ... stack (down
 * from the top). The heap is only for newlib's printf/dtoa after the control
 * loop; the loop itself is checked to allocate nothing (firmware_loop.cpp).
 */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rw)  : ORIGIN = 0x20000000, LENGTH = 4M
}

/* Reserved below __stack_top__; the link fails if .data+.bss leave less. */
__stack_size__ = 64K;

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))         /* must be first: the core reads it at address 0 */
    *(.text .text.*)
    . = ALIGN(4);
  } > FLASH

  .rodata :
  {
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  /* Unwind tables: the code is built with -fno-exceptions, but prebuilt
   * libgcc/newlib objects may still carry entries. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  /* Static constructors, run by Reset_Handler (startup_cm4f.c). */
  .init_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
    /* Destructors never run (main's return ends the program), but newlib
     * references the symbols. */
    __fini_array_start = .;
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
    __fini_array_end = .;
  } > FLASH

  .data :
  {
    . = ALIGN(4);
    __data_start__ = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > FLASH
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  . = ALIGN(8);
  end = .;                                  /* newlib's _sbrk starts the heap here */
  __stack_top__ = ORIGIN(RAM) + LENGTH(RAM);
  ASSERT(end + __stack_size__ <= __stack_top__, "RAM overflow: .data + .bss leave no room for the stack")
}
