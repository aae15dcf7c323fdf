/* The C firmware's memory, the budget of the Rust firmware's memory.x: an STM32F407VG's
   1 MiB flash (768 KiB for the program and the embedded views, the last two 128 KiB sectors
   as STORE for the instance store and the saved agent) and 128 KiB SRAM. Under QEMU
   (mps2-an386) these addresses are SSRAM, so STORE is written by plain stores there. The
   link fails when the program, the statics or the store overflow their region. */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 768K
  STORE (rw) : ORIGIN = 0x000C0000, LENGTH = 256K
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 128K
}

ENTRY(reset_handler)
_stack_top = ORIGIN(RAM) + LENGTH(RAM);

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH
  .text : {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
  .data : {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  _sidata = LOADADDR(.data);
  .bss (NOLOAD) : {
    _sbss = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM
  .store (NOLOAD) : { *(.store .store.*) } > STORE
}

/* At least 8 KiB of stack above the statics (the run measures the peak and fails when the
   stack came within 1 KiB of the statics). */
ASSERT(_ebss + 8K <= _stack_top, "the statics leave less than 8 KiB of stack")
