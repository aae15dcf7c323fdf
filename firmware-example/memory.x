/* The budget of an STM32F407VG (Cortex-M4F): 1 MiB flash, 128 KiB SRAM (SRAM1 + SRAM2,
   contiguous at 0x2000_0000; the 64 KiB CCM is not used). The last two 128 KiB flash
   sectors (10 and 11) are STORE, where the instance memories and the saved agent live; the
   program and the embedded views get the other 768 KiB. The linker fails when the program
   or the statics overflow their region.

   Under QEMU (mps2-an386) the same addresses are SSRAM, so STORE is written by plain stores
   there; on the part, a flash driver behind lense_core::FlashRegion programs it. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 768K
  STORE : ORIGIN = 0x000C0000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}

_store_start = ORIGIN(STORE);
_store_end = ORIGIN(STORE) + LENGTH(STORE);
