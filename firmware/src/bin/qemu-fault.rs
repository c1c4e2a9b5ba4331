//! Executes an undefined instruction on purpose under QEMU, to prove that a
//! HardFault exits QEMU with a failure status and reports itself (see
//! `tests/tests/firmware_qemu.rs`). On the host it only builds, to a stub that
//! fails.
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(target_os = "none")]
mod board {
    use cortex_m_rt::entry;
    use railmon_firmware::qemu::println;

    railmon_firmware::fault_handlers!();

    #[entry]
    fn main() -> ! {
        println("qemu-fault: about to fault");
        // UsageFault, escalated to HardFault since it is not enabled.
        cortex_m::asm::udf()
    }
}

railmon_firmware::host_stub!("qemu-fault");
