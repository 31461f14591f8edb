//! fap-espeak against the real libespeak-ng (Debian's 1.51: `apt-get install
//! espeak-ng libespeak-ng-dev`, as `scripts/install-test-deps` does).

mod common;
mod events;
mod source;
