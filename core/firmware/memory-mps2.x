/* QEMU mps2-an385/an386 (hw/arm/mps2.c): ZBT SSRAM1 at 0 (vector table fetched from 0x0) and
   SSRAM2&3 at 0x20000000. The board has far more than the unit's budget. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
