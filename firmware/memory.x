/* QEMU `-machine mps2-an386` (Arm AN386, Cortex-M4F): 4 MiB of code SSRAM
   (SSRAM1) at 0x00000000, where the vector table must sit, and 4 MiB of data
   SSRAM (SSRAM2/3) at 0x20000000. QEMU loads the ELF's segments with -kernel;
   "FLASH" here is RAM that nothing writes after the load.

   The data SSRAM is split in three:
   - RAM: the firmware's own statics and stack, what a real board needs (the
     cost report measures this region against the 64 KiB budget);
   - REPLAY: the sensor recording the replayed ADXL355 serves, loaded from
     the host at start-up: it stands in for the sensor, a real board has no
     such buffer;
   - LOGFLASH: the NOR flash the event log lives in (emulated in RAM; the
     board has no flash controller). */
MEMORY
{
  FLASH    : ORIGIN = 0x00000000, LENGTH = 4M
  RAM      : ORIGIN = 0x20000000, LENGTH = 512K
  REPLAY   : ORIGIN = 0x20080000, LENGTH = 3328K
  LOGFLASH : ORIGIN = 0x203C0000, LENGTH = 256K
}

SECTIONS
{
  .replay (NOLOAD) : ALIGN(4) { *(.replay .replay.*); } > REPLAY
  .logflash (NOLOAD) : ALIGN(4096) { *(.logflash .logflash.*); } > LOGFLASH
}
INSERT AFTER .bss;

/* The stack starts at the top of RAM (cortex-m-rt's default) and may grow
   down to the end of .bss: all of RAM but the statics. The modal analysis
   binary needs a few tens of KiB (24x24 f64 matrices); insist on room. */
ASSERT(_stack_start - _stack_end >= 256K,
       "railmon-firmware: less than 256 KiB of RAM left for the stack");
