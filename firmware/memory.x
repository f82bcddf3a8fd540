/* QEMU's mps2-an386 (Cortex-M4F): the code memory at 0, the data memory at 0x20000000.
   The board has 4 MB of each; the firmware is held to 256 KiB of flash and 64 KiB of
   RAM (the stack included), as a small microcontroller would give it. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 1M
}
