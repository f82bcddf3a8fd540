/* QEMU's mps2-an386 (Cortex-M4F): code memory at 0, data memory at 0x20000000. The
   board has 4 MB of each; the firmware is held to 256 KiB of flash and 64 KiB of RAM,
   the stack included, as a small microcontroller would give it.

   The stack is placed below the static data, at the start of RAM: one that overflows
   leaves RAM (a fault the desktop sees as a board that stopped answering) instead of
   overwriting the controller. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  STACK : ORIGIN = 0x20000000, LENGTH = 28K
  RAM   : ORIGIN = 0x20007000, LENGTH = 36K
}

_stack_start = ORIGIN(STACK) + LENGTH(STACK);
_stack_end = ORIGIN(STACK);
