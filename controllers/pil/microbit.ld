/* Linker script of the processor-in-the-loop image for QEMU's `microbit`
 * machine (Nordic nRF51822: Cortex-M0, 256 KB flash at 0x0, 16 KB SRAM at
 * 0x20000000).
 *
 * No bootloader: the vector table is at 0x0, where the core reads the
 * initial SP and the reset vector. The stack is a fixed 2 KB reserve at the
 * top of RAM, as on the Nano 33 IoT (controllers/firmware/samd21g18a.ld);
 * the linker fails if .data + .bss + stack do not fit. No heap: the
 * portable flight code never allocates.
 *
 * Used by scripts/pil_image.sh (controllers/pil/README.md).
 */

OUTPUT_FORMAT("elf32-littlearm", "elf32-bigarm", "elf32-littlearm")
OUTPUT_ARCH(arm)
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 16K
}

__stack_size = 2K;
_estack = ORIGIN(RAM) + LENGTH(RAM);   /* initial SP (full-descending) */
_sstack = _estack - __stack_size;

SECTIONS
{
  .text :
  {
    . = ALIGN(4);
    KEEP(*(.isr_vector))               /* must come first: SP, Reset, ... */
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    *(.rodata .rodata.* .gnu.linkonce.r.*)

    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;

    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  . = ALIGN(4);
  _sidata = LOADADDR(.data);           /* .data initial values in flash */

  .data :
  {
    . = ALIGN(4);
    _sdata = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    _sbss = .;
    __bss_start__ = _sbss;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
    __bss_end__ = _ebss;
  } > RAM

  /* newlib's _sbrk (nosys.specs) wants `end`; nothing should call it. */
  end = _ebss;
  _end = _ebss;

  ASSERT(_ebss <= _sstack, "RAM overflow: .data + .bss + the 2 KB stack exceed 16 KB")

  /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) }

  .ARM.attributes 0 : { KEEP(*(.ARM.attributes)) }
}
