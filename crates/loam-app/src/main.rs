//! `loam`: the desktop sandbox (no arguments) and the command line (`cli`). In a browser
//! (wasm32, web/build.sh) it is the sandbox alone, in a canvas that fills the page.

// The browser build leaves the command line out: what only it uses is unused there.
#![cfg_attr(target_arch = "wasm32", allow(dead_code))]

#[cfg(not(target_arch = "wasm32"))]
mod bench;
mod error;
mod files;
#[cfg(test)]
mod fuzz;
#[cfg(not(target_arch = "wasm32"))]
mod mesh;
mod params;
#[cfg(not(target_arch = "wasm32"))]
mod progress;
#[cfg(not(target_arch = "wasm32"))]
mod render;
mod sandbox;
#[cfg(not(target_arch = "wasm32"))]
mod report;
mod scene;
#[cfg(not(target_arch = "wasm32"))]
mod sim;
#[cfg(not(target_arch = "wasm32"))]
mod simulate;
#[cfg(not(target_arch = "wasm32"))]
mod vtk;

#[cfg(not(target_arch = "wasm32"))]
mod cli;

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    cli::main();
}

#[cfg(target_arch = "wasm32")]
fn main() {
    sandbox::web::start();
}

