//! `gimcodec`: convert meshes to geometry images, encode and decode `.gim` files, inspect and measure them. The
//! flags live in `cli.rs`, each subcommand in `commands/` (and `rd/`), over library calls.

/// `println!` that ends the program quietly when stdout is closed (`gimcodec info x.gim | head`) instead of
/// panicking.
macro_rules! outln {
    ($($t:tt)*) => { $crate::output::stdout_line(format_args!($($t)*)) };
}

mod cli;
mod commands;
mod json;
mod output;
mod rd;

use clap::Parser;
use cli::{Cli, Command};
use commands::*;

/// Parses the command line; a usage error is printed on one line, like every other error, and exits with 2.
fn parse() -> Cli {
    match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            let text = e.render().to_string();
            let lines: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                .collect();
            let msg = lines.join(" ");
            eprintln!("gimcodec: error: {}", msg.trim_start_matches("error: "));
            std::process::exit(2);
        }
    }
}

/// glibc hands every block of 128 KB or more back to the kernel when it is freed, so the next one of that size
/// faults its pages in again. A run of this tool frees and reallocates image-sized buffers phase after phase (read,
/// transform, code, check) and is short-lived: keeping freed memory in the heap saves a third of the page faults of
/// an `encode` and 10–20 % of its time. 32 MB is glibc's largest mmap threshold; larger blocks are still mapped.
///
/// What is left is first touch: a 257² decode to a mesh touches about 8 MB, two thousand 4 KB page faults that
/// were a fifth of the process's time. So the heap is grown by 32 MB at once and the kernel is asked to back it with
/// 2 MB pages where it can (transparent huge pages, "madvise" mode or "always"), with every thread allocating from
/// it: about two hundred faults instead, and a quarter less time. Where the kernel says no, this is the 4 KB heap
/// of before. One arena for every thread (`one_arena`) is what lets the decoder's threads use that region; the
/// converter's threads allocate often enough that sharing one costs it about 5 %, so they keep their own.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn tune_heap(one_arena: bool) {
    extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
        fn malloc(size: usize) -> *mut u8;
        fn free(p: *mut u8);
        fn sbrk(increment: isize) -> *mut u8;
        fn madvise(addr: *mut u8, len: usize, advice: i32) -> i32;
    }
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_TOP_PAD: i32 = -2;
    const M_MMAP_THRESHOLD: i32 = -3;
    const M_ARENA_MAX: i32 = -8;
    const MADV_HUGEPAGE: i32 = 14;
    const HUGE_PAGE: usize = 2 << 20;
    const HEAP: usize = 32 << 20;
    // SAFETY: mallopt only sets allocator parameters, and it is called before any thread exists; a refused value
    // (returns 0) leaves glibc's default, which is correct, only slower. The block from malloc is freed unused.
    // sbrk(0) only reads the break. madvise is given whole pages of the heap glibc just grew (from the block's
    // start, rounded up, to the break) and changes how they are backed, not what they hold; a refusal is harmless.
    unsafe {
        mallopt(M_MMAP_THRESHOLD, HEAP as i32);
        mallopt(M_TRIM_THRESHOLD, 2 * HEAP as i32);
        // Threads would otherwise get arenas of their own, outside the region below.
        if one_arena {
            mallopt(M_ARENA_MAX, 1);
        }
        mallopt(M_TOP_PAD, HEAP as i32);
        // Larger than what is free in the heap at start-up, so glibc grows the heap for it, by the pad as well.
        // It writes the new top's header just past the block: the huge pages start at the first 2 MB boundary
        // after that (a 2 MB range with one 4 KB page in it already stays in 4 KB pages).
        const PROBE: usize = 256 << 10;
        let block = malloc(PROBE);
        if !block.is_null() {
            let start = (block as usize + PROBE + 64).next_multiple_of(HUGE_PAGE);
            let end = sbrk(0) as usize;
            if end > start {
                madvise(start as *mut u8, end - start, MADV_HUGEPAGE);
            }
            free(block);
            // The heap below that boundary cannot have huge pages: keep it taken, untouched (it costs address
            // space only), so that what follows is allocated from the boundary on. (A malloc whose result goes
            // unused is one the optimizer may remove.)
            std::hint::black_box(malloc(start - block as usize - 64));
        }
        // glibc's default pad again for any growth past the region.
        mallopt(M_TOP_PAD, 128 << 10);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn tune_heap(_one_arena: bool) {}

fn main() {
    let cli = parse();
    // Before any thread exists. The commands that code and decode images, not those that convert meshes.
    tune_heap(match &cli.command {
        Command::Decode(_) | Command::Info { .. } => true,
        Command::Encode(a) => !commands::is_mesh(&a.input),
        _ => false,
    });
    let result = match cli.command {
        Command::Encode(a) => encode::run(a),
        Command::Decode(a) => decode::run(a),
        Command::Info { input, json } => info::run(&input, json),
        Command::Demo { out } => demo::run(&out),
        Command::Generate {
            surface,
            size,
            output,
            normal_map,
        } => generate::run(surface, size, &output, normal_map),
        Command::Check {
            mesh,
            largest_component,
            strict,
            convert,
        } => convert::check(&mesh, largest_component, strict, convert),
        Command::Convert(a) => convert::run(a),
        Command::Render {
            input,
            output,
            size,
            flat,
        } => psnr::render(&input, &output, size, flat),
        Command::Rd(a) => rd::run(a),
        Command::Psnr {
            original,
            reconstruction,
            samples,
            seed,
            json,
        } => psnr::run(&original, &reconstruction, samples, seed, json),
    };
    if let Err(e) = result {
        let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
        eprintln!("gimcodec: error: {}", chain.join(": "));
        std::process::exit(1);
    }
}
