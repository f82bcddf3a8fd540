//! The serial line: the CMSDK APB UART 0 of QEMU's MPS2 boards, polled.

const UART0: usize = 0x4000_4000;
const UART_DATA: *mut u32 = UART0 as *mut u32;
const UART_STATE: *mut u32 = (UART0 + 0x04) as *mut u32;
const UART_CTRL: *mut u32 = (UART0 + 0x08) as *mut u32;
const UART_BAUDDIV: *mut u32 = (UART0 + 0x10) as *mut u32;

/// Enable the transmitter and the receiver.
pub fn init() {
    // SAFETY: the UART's registers, this board's fixed addresses.
    unsafe {
        UART_BAUDDIV.write_volatile(16);
        UART_CTRL.write_volatile(0b11); // TX and RX enabled
    }
}

/// Send `bytes`, each once the transmitter has room.
pub fn write(bytes: &[u8]) {
    for &b in bytes {
        // SAFETY: as above.
        unsafe {
            while UART_STATE.read_volatile() & 1 != 0 {}
            UART_DATA.write_volatile(b as u32);
        }
    }
}

/// The next byte received, waiting for it.
pub fn read() -> u8 {
    // SAFETY: as above.
    unsafe {
        while UART_STATE.read_volatile() & 2 == 0 {}
        UART_DATA.read_volatile() as u8
    }
}
