//! Panics on purpose under QEMU, to prove that a panic exits QEMU with a
//! failure status and prints its message (see `tests/tests/firmware_qemu.rs`).
//! On the host it only builds, to a stub that fails.
#![cfg_attr(target_os = "none", no_std, no_main)]

/// What the deliberate panic says.
#[cfg(target_os = "none")]
const MESSAGE: &str = "deliberate panic from qemu-panic";

#[cfg(target_os = "none")]
mod board {
    use cortex_m_rt::entry;
    use railmon_firmware::qemu::{exit_success, println};

    railmon_firmware::fault_handlers!();

    #[entry]
    fn main() -> ! {
        println("qemu-panic: about to panic");
        // Read through a volatile so the compiler cannot prove the panic
        // unconditional and drop the code after it.
        let go = true;
        if unsafe { core::ptr::read_volatile(&go) } {
            panic!("{}", super::MESSAGE);
        }
        exit_success()
    }
}

railmon_firmware::host_stub!("qemu-panic");
