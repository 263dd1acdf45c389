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
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_THRESHOLD: i32 = -3;
    // SAFETY: mallopt only sets allocator parameters; it is called before any thread exists. A refused value
    // (returns 0) leaves glibc's default, which is correct, only slower.
    unsafe {
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
        mallopt(M_TRIM_THRESHOLD, 64 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}

fn main() {
    keep_freed_memory();
    let result = match parse().command {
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
