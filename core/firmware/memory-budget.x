/* The onboard unit's budget (issue 6 §4): code <= 256 KiB flash, static RAM + stack <= 64 KiB.
   FW_MEMORY_X=memory-budget.x makes the link fail if .data+.bss do not fit; the stack (top of
   RAM, growing down) must fit in what is left: run it under QEMU to check (mps2 RAM exists there). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
