//! Hangs on purpose, for the tests: starts the watchdog, prints
//! `qemu-hang: about to hang`, then spins without feeding it. The
//! watchdog's interrupt (the NMI) must end QEMU with a failure status, so a
//! firmware stuck in a loop cannot pass as success, nor run forever.
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(target_os = "none")]
mod board {
    use cortex_m_rt::entry;
    use railmon_firmware::qemu::{println, CmsdkWatchdog};

    railmon_firmware::fault_handlers!();
    railmon_firmware::watchdog_nmi!();

    /// Short, so the test is quick: 50 ms of QEMU's virtual time.
    const WATCHDOG_MS: u32 = 50;

    #[entry]
    fn main() -> ! {
        let _watchdog = CmsdkWatchdog::start(WATCHDOG_MS);
        println("qemu-hang: about to hang");
        loop {
            cortex_m::asm::nop();
        }
    }
}

railmon_firmware::host_stub!("qemu-hang");
