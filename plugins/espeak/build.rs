//! Links Debian's libespeak-ng (package `libespeak-ng-dev`, which puts
//! `libespeak-ng.so` on the default library path). No bindgen: the few
//! declarations this crate needs are written by hand in `src/ffi.rs`.

fn main() {
    println!("cargo:rustc-link-lib=espeak-ng");
    println!("cargo:rerun-if-changed=build.rs");
}
