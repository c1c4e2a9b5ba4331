/* STM32F411RE (NUCLEO-F411RE): 512 KiB of flash at 0x08000000, 128 KiB of
   SRAM at 0x20000000 (RM0383, section 2.3 "Memory map"). */
MEMORY
{
  /* Sectors 0-5 (256 KiB) for the program; sectors 6 and 7
     (0x08040000-0x0807FFFF, 128 KiB each) hold the event log. */
  FLASH : ORIGIN = 0x08000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
