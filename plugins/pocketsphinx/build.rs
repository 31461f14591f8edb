//! Links Debian's libpocketsphinx and libsphinxbase (packages
//! `libpocketsphinx-dev` and `libsphinxbase-dev`, which put the `.so`
//! symlinks on the default library path). No bindgen: the few declarations
//! this crate needs are written by hand in `src/ffi.rs`.

fn main() {
    println!("cargo:rustc-link-lib=pocketsphinx");
    println!("cargo:rustc-link-lib=sphinxbase");
    println!("cargo:rerun-if-changed=build.rs");
    // The runtime libraries alone (libpocketsphinx3) have no `.so` symlink,
    // and the link then fails with a bare "cannot find -lpocketsphinx":
    // say which packages give it.
    let dirs = [
        "/usr/lib/x86_64-linux-gnu",
        "/usr/lib/aarch64-linux-gnu",
        "/usr/lib",
        "/usr/local/lib",
    ];
    let found = |name: &str| {
        dirs.iter()
            .any(|d| std::path::Path::new(d).join(name).exists())
    };
    if cfg!(target_os = "linux") && !(found("libpocketsphinx.so") && found("libsphinxbase.so")) {
        println!(
            "cargo:warning=libpocketsphinx.so or libsphinxbase.so not found: install Debian's \
             libpocketsphinx-dev and libsphinxbase-dev (scripts/install-test-deps does)"
        );
    }
}
