//! Cortex-M4F firmware for QEMU's `mps2-an386`: one generated table (chosen
//! at build time by `SUSPCTL_FW_TABLE`, see `build.rs`) in flash, measurement
//! sequences read from the host file `fw_in.bin` and the commands written to
//! `fw_out.bin`, both by semihosting (`scripts/m4.py` writes, runs and
//! reads them). Every step goes through the never-inlined [`fw_step`], called
//! only from [`fw_run`], so an instruction trace can count each step.
//!
//! `fw_in.bin` (little endian): `b"FWIN"`, then u32 sequences, steps per
//! sequence, n (states), p (measurements); then per sequence n f64 (the
//! estimate to start from) and steps x p f64 (the measurements, rounded to
//! the table's float type as `as` does). `fw_out.bin`: `b"FWOT"`, the table's
//! first 64 bytes (its header, checksum included), then per step the bits of
//! `f` and `u_target` (the table's float width), `region` and `status` (u32),
//! and the bits of `current` (the table's float width; zero without a valve map).
//! Semihosting stdout gets one line, the stack high-water marks.
#![no_std]
#![no_main]

use core::mem::MaybeUninit;
use core::panic::PanicInfo;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln, syscall};
use suspctl_core::table::{MAX_MEASUREMENTS, MAX_STATES};
use suspctl_core::{Command, Controller, Real, State};

mod table {
    include!(concat!(env!("OUT_DIR"), "/table.rs"));
}
use table::T;

/// Stack bytes painted below `main`'s frame to find the deepest use.
const PAINT: usize = 32 * 1024;
const PAINT_WORD: u32 = 0x5a5a_a5a5;
/// Host I/O chunk, bytes.
const CHUNK: usize = 4096;
/// The harness's I/O buffers, in `.uninit` so that `.data` + `.bss` and
/// the stack are what the controller needs (the README's RAM figures).
#[link_section = ".uninit.fw_io"]
static mut IO: MaybeUninit<[[u8; CHUNK]; 2]> = MaybeUninit::uninit();

/// One controller step; never inlined, so a trace sees where it starts and ends.
#[no_mangle]
#[inline(never)]
pub fn fw_step(ctl: &Controller<'_, T>, st: &mut State<T>, y: &[T]) -> Command<T> {
    ctl.step(st, y)
}

/// A loop of `2 n` instructions (`subs`, `bne`) plus its return, for
/// checking the instruction count against a known one.
#[no_mangle]
#[inline(never)]
pub extern "C" fn fw_loop(n: u32) {
    // SAFETY: touches one register only; n >= 1 keeps the count 2 n.
    unsafe { core::arch::asm!("2:", "subs {0}, {0}, #1", "bne 2b", inout(reg) n.max(1) => _, options(nomem, nostack)) };
}

extern "C" {
    static _stack_start: u32;
}

#[entry]
fn main() -> ! {
    let top = cortex_m::register::msp::read() as usize;
    paint(top);
    fw_loop(1000);
    fw_loop(3000);
    let ctl = match table::controller() {
        Ok(c) => c,
        Err(e) => fail(format_args!("table {} rejected: {}", table::NAME, e.reason())),
    };
    // SAFETY: the only reference ever taken to IO, once, zeroed in place
    // (a zeroed array built on the stack first would overwrite the paint).
    let [a, b] = unsafe {
        let io = &mut *core::ptr::addr_of_mut!(IO);
        core::ptr::write_bytes(io.as_mut_ptr(), 0, 1);
        io.assume_init_mut()
    };
    let mut input = Host::open(b"fw_in.bin\0", 1, a);
    let mut output = Host::open(b"fw_out.bin\0", 5, b);
    if input.u32() != u32::from_le_bytes(*b"FWIN") {
        fail(format_args!("fw_in.bin: not an input file (magic)"));
    }
    let (sequences, steps, n, p) = (input.u32(), input.u32(), input.u32() as usize, input.u32() as usize);
    let h = ctl.header();
    if n != h.n || p != h.measurements {
        fail(format_args!("fw_in.bin: n = {n}, p = {p}, but table {} has n = {}, p = {}", table::NAME, h.n, h.measurements));
    }
    output.put(b"FWOT");
    output.put(&table::bytes()[..64]);
    let step_sp = fw_run(&ctl, &mut input, &mut output, sequences, steps);
    output.flush();
    let low = deepest(top);
    // A linker symbol (cortex-m-rt's initial stack pointer): only its address is taken.
    let reset = core::ptr::addr_of!(_stack_start) as usize;
    hprintln!("stack: {} bytes from reset, {} bytes from the call of fw_step", reset - low, step_sp - low);
    debug::exit(debug::EXIT_SUCCESS);
    loop {}
}

/// Runs every sequence from its start estimate, each step through
/// [`fw_step`]; returns the stack pointer at the first call (bytes).
#[no_mangle]
#[inline(never)]
pub fn fw_run(ctl: &Controller<'_, T>, input: &mut Host, output: &mut Host, sequences: u32, steps: u32) -> usize {
    let (n, p) = (ctl.header().n, ctl.header().measurements);
    let mut sp = 0;
    for _ in 0..sequences {
        let mut st = State::<T>::default();
        for x in st.x_hat.iter_mut().take(n.min(MAX_STATES)) {
            *x = T::of(input.f64());
        }
        for _ in 0..steps {
            let mut y = [T::of(0.0); MAX_MEASUREMENTS];
            for v in y.iter_mut().take(p) {
                *v = T::of(input.f64());
            }
            if sp == 0 {
                sp = cortex_m::register::msp::read() as usize;
            }
            let c = fw_step(ctl, &mut st, &y[..p]);
            output.put(&c.f.to_le_bytes());
            output.put(&c.u_target.to_le_bytes());
            output.put(&(c.region as u32).to_le_bytes());
            output.put(&u32::from(c.status.code()).to_le_bytes());
            output.put(&c.current.to_le_bytes());
        }
    }
    sp
}

/// A host file by semihosting, read or written through a chunk buffer.
pub struct Host {
    fd: usize,
    buf: &'static mut [u8; CHUNK],
    pos: usize,
    len: usize,
}

impl Host {
    /// Opens `name` (NUL-terminated) in semihosting `mode` (1 "rb", 5 "wb").
    fn open(name: &[u8], mode: usize, buf: &'static mut [u8; CHUNK]) -> Host {
        // SAFETY: `name` is NUL-terminated and outlives the call.
        let fd = unsafe { syscall!(OPEN, name.as_ptr(), mode, name.len() - 1) };
        if fd == usize::MAX {
            fail(format_args!("cannot open {}", core::str::from_utf8(&name[..name.len() - 1]).unwrap_or("?")));
        }
        Host { fd, buf, pos: 0, len: 0 }
    }

    fn byte(&mut self) -> u8 {
        if self.pos == self.len {
            // SAFETY: the buffer is ours and CHUNK bytes long; READ returns the bytes not read.
            let missing = unsafe { syscall!(READ, self.fd, self.buf.as_mut_ptr(), CHUNK) };
            self.len = CHUNK - missing.min(CHUNK);
            self.pos = 0;
            if self.len == 0 {
                fail(format_args!("fw_in.bin: shorter than its header says"));
            }
        }
        self.pos += 1;
        self.buf[self.pos - 1]
    }

    fn array<const K: usize>(&mut self) -> [u8; K] {
        core::array::from_fn(|_| self.byte())
    }

    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.array())
    }

    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.array())
    }

    fn put(&mut self, bytes: &[u8]) {
        for &b in bytes {
            if self.len == CHUNK {
                self.flush();
            }
            self.buf[self.len] = b;
            self.len += 1;
        }
    }

    fn flush(&mut self) {
        // SAFETY: the first `len` bytes of the buffer are ours; WRITE returns the bytes not written.
        let missing = unsafe { syscall!(WRITE, self.fd, self.buf.as_ptr(), self.len) };
        if missing != 0 {
            fail(format_args!("fw_out.bin: write failed"));
        }
        self.len = 0;
    }
}

/// Fills the `PAINT` bytes below `top` (the stack pointer in `main`, into
/// which this is inlined: nothing lives below it) with `PAINT_WORD`.
#[inline(always)]
fn paint(top: usize) {
    for a in (top - PAINT..top).step_by(4) {
        // SAFETY: free stack below the current frame (RAM is 4 MiB; PAINT is far less).
        unsafe { core::ptr::write_volatile(a as *mut u32, PAINT_WORD) };
    }
}

/// The lowest stack address written since [`paint`] (bytes).
fn deepest(top: usize) -> usize {
    let mut a = top - PAINT;
    // SAFETY: the painted range, read back.
    while a < top && unsafe { core::ptr::read_volatile(a as *const u32) } == PAINT_WORD {
        a += 4;
    }
    a
}

fn fail(msg: core::fmt::Arguments<'_>) -> ! {
    hprintln!("suspctl-firmware: {}", msg);
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    fail(format_args!("panic: {}", info))
}
