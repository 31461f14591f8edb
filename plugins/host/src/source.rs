//! An instance of a plugin as a `fap_source::FapSource`.

use std::ffi::c_void;
use std::mem::size_of;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::ptr::{self, NonNull};
use std::sync::{Arc, Mutex, RwLock};

use fap_plugin_abi::{
    self as abi, FAP_ABI_MAJOR, FAP_ABI_MINOR, FapAudio, FapHost, FapInstance, FapStatus, FapStr,
    FapStreamInfo,
};
use fap_source::{Audio, FapSource, Pull, SourceError, StreamInfo};

use crate::error::{HostError, PluginRef};
use crate::library::{Loaded, PluginInfo};

/// How much a plugin's log message matters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LogLevel {
    /// Something failed.
    Error,
    /// Something looks wrong but the work goes on.
    Warn,
    /// Progress a user may want to see.
    Info,
    /// Detail for plugin developers.
    Debug,
}

impl LogLevel {
    fn from_abi(level: u32) -> LogLevel {
        match level {
            abi::FAP_LOG_ERROR => LogLevel::Error,
            abi::FAP_LOG_WARN => LogLevel::Warn,
            abi::FAP_LOG_INFO => LogLevel::Info,
            // Unknown levels are kept, as the least important.
            _ => LogLevel::Debug,
        }
    }
}

/// Where plugins' log messages go: `(plugin id, level, message)`.
pub type Logger = Arc<dyn Fn(&str, LogLevel, &str) + Send + Sync>;

static LOGGER: RwLock<Option<Logger>> = RwLock::new(None);

/// Sends plugins' log messages to `logger` instead of standard error (the
/// default, one line per message: `id: level: message`). The logger may be
/// called from any thread (ABI.md §2).
pub fn set_logger(logger: Logger) {
    *LOGGER.write().unwrap_or_else(|p| p.into_inner()) = Some(logger);
}

/// The host side of one instance: its `FapHost` and the error the plugin
/// reported during the call in progress. Allocated before `create` and freed
/// after `destroy` returns, so the plugin may keep the `FapHost` pointer
/// (ABI.md §1).
struct HostContext {
    host: FapHost,
    id: String,
    error: Mutex<Option<String>>,
}

unsafe extern "C" fn host_log(data: *mut c_void, level: u32, message: FapStr) {
    // A panic must not unwind into the plugin: swallow it (a logger that
    // panics loses its line).
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: host_data is the HostContext we gave this instance; it
        // lives until destroy returns, and is only read here (ABI.md §1).
        let context = unsafe { &*data.cast::<HostContext>() };
        // SAFETY: the message is borrowed for the call (ABI.md §1).
        let message = unsafe { lossy(message) };
        let level = LogLevel::from_abi(level);
        let logger = LOGGER.read().unwrap_or_else(|p| p.into_inner()).clone();
        match logger {
            Some(logger) => logger(&context.id, level, &message),
            None => eprintln!("{}: {level:?}: {message}", context.id),
        }
    }));
}

unsafe extern "C" fn host_set_error(data: *mut c_void, message: FapStr) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as in host_log.
        let context = unsafe { &*data.cast::<HostContext>() };
        // SAFETY: the message is borrowed for the call (ABI.md §1).
        let message = unsafe { lossy(message) };
        *context.error.lock().unwrap_or_else(|p| p.into_inner()) = Some(message);
    }));
}

/// The most characters of a plugin's message (an error, a log line) that
/// the host passes on.
pub const MAX_PLUGIN_MESSAGE_CHARS: usize = 1024;

/// The text of a borrowed string; invalid UTF-8 is replaced, a null pointer
/// with a length reads as a note saying so.
///
/// # Safety
/// As [`FapStr::as_bytes`].
unsafe fn lossy(s: FapStr) -> String {
    // SAFETY: by the caller's guarantee.
    match unsafe { s.as_bytes() } {
        // A plugin's text is not to be trusted either: control characters
        // escaped, at most MAX_PLUGIN_MESSAGE_CHARS kept.
        Some(bytes) => mpeg4_fap::quote::quote_bytes_limited(bytes, MAX_PLUGIN_MESSAGE_CHARS),
        None => format!("(a null string of length {})", s.len),
    }
}

/// One running instance of a plugin: a [`FapSource`] whose calls go to the
/// plugin. Destroys the instance when dropped; the library stays loaded.
///
/// What the plugin sends is checked (ABI.md §4): frames are validated with
/// [`mpeg4_fap::FapFrame::validate`], frame times must not go backwards between seeks,
/// statuses must be known ones. After the plugin panics, every call fails
/// without reaching the plugin again.
pub struct PluginSource {
    plugin: &'static Loaded,
    // Made by Box::into_raw and freed in Drop after `destroy`: the plugin
    // holds a pointer into it, so it must not move or be freed before.
    context: NonNull<HostContext>,
    instance: NonNull<FapInstance>,
    info: StreamInfo,
    poisoned: Option<String>,
    last_time_us: Option<i64>,
}

// SAFETY: an instance may be called from any thread, one call at a time
// (ABI.md §2), which `&mut self` on every call guarantees; HostContext is
// only read, through its Mutex, from other threads.
unsafe impl Send for PluginSource {}

impl PluginSource {
    pub(crate) fn create(plugin: &'static Loaded, config_json: &str) -> Result<Self, HostError> {
        let plugin_ref = plugin.info.plugin_ref();
        let config = if config_json.trim().is_empty() {
            "{}"
        } else {
            config_json
        };
        if let Err(e) = serde_json::from_str::<serde_json::Value>(config) {
            let message = e.to_string();
            let message = match message.rfind(" at line ") {
                Some(at) => message[..at].to_owned(),
                None => message,
            };
            return Err(HostError::ConfigSyntax {
                plugin: plugin_ref,
                line: e.line(),
                column: e.column(),
                message,
            });
        }
        let context = Box::into_raw(Box::new(HostContext {
            host: FapHost {
                abi_major: FAP_ABI_MAJOR,
                abi_minor: FAP_ABI_MINOR,
                struct_size: size_of::<FapHost>() as u32,
                host_data: ptr::null_mut(),
                log: Some(host_log),
                set_error: Some(host_set_error),
            },
            id: plugin.info.id.clone(),
            error: Mutex::new(None),
        }));
        // SAFETY: `context` was just allocated and is not shared yet.
        unsafe { (*context).host.host_data = context.cast() };
        // SAFETY: Box::into_raw never returns null.
        let context = unsafe { NonNull::new_unchecked(context) };
        let mut out: *mut FapInstance = ptr::null_mut();
        let create = plugin
            .table
            .create
            .expect("checked when the library was opened");
        // SAFETY: the FapHost lives until we free the context after destroy;
        // the configuration is borrowed for the call; `out` is ours
        // (ABI.md §1).
        let status = unsafe {
            create(
                &raw const (*context.as_ptr()).host,
                FapStr::from_str(config),
                &mut out,
            )
        };
        let error = take_error(context);
        let instance = match (status, NonNull::new(out)) {
            (FapStatus::OK, Some(instance)) => instance,
            (status, _) => {
                // Nothing to destroy: a failed create makes no instance (if it
                // wrote one anyway, it is leaked rather than trusted).
                // SAFETY: made by Box::into_raw above; the plugin has no
                // instance that could use it.
                drop(unsafe { Box::from_raw(context.as_ptr()) });
                let message = match (status, error) {
                    (FapStatus::OK, _) => "returned OK but no instance".to_owned(),
                    (_, Some(message)) => message,
                    (_, None) => "the plugin gave no message".to_owned(),
                };
                let status = match status {
                    FapStatus::OK => FapStatus::FAILED,
                    s => s,
                };
                return Err(start_failure(&plugin_ref, "create", status, message));
            }
        };
        let mut source = PluginSource {
            plugin,
            context,
            instance,
            info: StreamInfo {
                fps_num: 0,
                fps_den: 0,
                duration_us: None,
            },
            poisoned: None,
            last_time_us: None,
        };
        let mut raw = FapStreamInfo::default();
        let stream_info = plugin
            .table
            .stream_info
            .expect("checked when the library was opened");
        // SAFETY: a live instance, called once at a time; `raw` is ours.
        let status = unsafe { stream_info(source.instance.as_ptr(), &mut raw) };
        if status != FapStatus::OK {
            let message = take_error(context).unwrap_or_else(|| "no message".to_owned());
            // `source` drops here and destroys the instance.
            return Err(start_failure(&plugin_ref, "stream_info", status, message));
        }
        if raw.fps_num == 0 || raw.fps_den == 0 || raw.duration_us < -1 {
            return Err(HostError::Failed {
                plugin: plugin_ref,
                operation: "stream_info",
                status: "OK",
                message: format!(
                    "invalid stream info: frame rate {}/{}, duration {} us (the rate's terms must be \
                     non-zero, the duration -1 or more)",
                    raw.fps_num, raw.fps_den, raw.duration_us
                ),
            });
        }
        source.info = StreamInfo {
            fps_num: raw.fps_num,
            fps_den: raw.fps_den,
            duration_us: (raw.duration_us >= 0).then_some(raw.duration_us),
        };
        Ok(source)
    }

    /// What the plugin says about itself.
    pub fn plugin_info(&self) -> &PluginInfo {
        &self.plugin.info
    }

    /// Whether the plugin panicked; the instance then refuses every call.
    pub fn is_poisoned(&self) -> bool {
        self.poisoned.is_some()
    }

    fn plugin_ref(&self) -> PluginRef {
        self.plugin.info.plugin_ref()
    }

    fn check_poisoned(&self) -> Result<(), SourceError> {
        match &self.poisoned {
            Some(message) => Err(SourceError::failed(PluginFailure {
                plugin: self.plugin_ref(),
                operation: "calling",
                message: format!(
                    "{} is poisoned: it panicked earlier ({message})",
                    self.plugin_ref()
                ),
            })),
            None => Ok(()),
        }
    }

    /// The error for a failed call, with the message the plugin reported.
    fn failure(&mut self, operation: &'static str, status: FapStatus) -> SourceError {
        let message = take_error(self.context).unwrap_or_else(|| "no message".to_owned());
        let plugin = self.plugin_ref();
        let failure = |message: String| PluginFailure {
            plugin: plugin.clone(),
            operation,
            message,
        };
        match status {
            FapStatus::PANICKED => {
                self.poisoned = Some(message.clone());
                SourceError::failed(failure(format!("{plugin} panicked: {message}")))
            }
            FapStatus::IO => SourceError::Io(std::io::Error::other(failure(format!(
                "{plugin}: {operation}: {message}"
            )))),
            FapStatus::UNSUPPORTED => SourceError::Unsupported(operation),
            FapStatus::MALFORMED => SourceError::malformed(failure(format!(
                "{plugin}: {operation}: malformed input: {message}"
            ))),
            FapStatus::FAILED | FapStatus::INVALID_CONFIG => {
                SourceError::failed(failure(format!("{plugin}: {operation} failed: {message}")))
            }
            other => SourceError::failed(failure(format!(
                "{plugin}: {operation} returned an unknown status {} ({message})",
                other.0
            ))),
        }
    }

    fn invalid(&self, what: String) -> SourceError {
        SourceError::failed(PluginFailure {
            plugin: self.plugin_ref(),
            operation: "reading frames",
            message: format!("{} {what}", self.plugin_ref()),
        })
    }
}

/// What a plugin instance reported, or did wrong, while it played: the cause
/// inside the [`SourceError`]s that a [`PluginSource`] returns.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct PluginFailure {
    /// The plugin.
    pub plugin: PluginRef,
    /// The call that failed (`reading frames`, `seeking`, ...).
    pub operation: &'static str,
    /// The whole message: the plugin, the call, and what the plugin said.
    pub message: String,
}

/// The error for a failed `create` or `stream_info`.
fn start_failure(
    plugin: &PluginRef,
    operation: &'static str,
    status: FapStatus,
    message: String,
) -> HostError {
    let plugin = plugin.clone();
    match status {
        FapStatus::INVALID_CONFIG => HostError::InvalidConfig { plugin, message },
        FapStatus::PANICKED => HostError::Panicked {
            plugin,
            operation,
            message,
        },
        s if s.is_ok() || s.name() == "unknown" => HostError::Failed {
            plugin,
            operation,
            status: "unknown",
            message: format!(
                "returned status {} where a failure was due ({message})",
                s.0
            ),
        },
        s => HostError::Failed {
            plugin,
            operation,
            status: s.name(),
            message,
        },
    }
}

fn take_error(context: NonNull<HostContext>) -> Option<String> {
    // SAFETY: the context lives until Drop frees it; only shared access.
    let context = unsafe { context.as_ref() };
    context
        .error
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .take()
}

impl FapSource for PluginSource {
    fn info(&self) -> StreamInfo {
        self.info.clone()
    }

    fn pull(&mut self) -> Result<Pull, SourceError> {
        self.check_poisoned()?;
        let next_frame = self
            .plugin
            .table
            .next_frame
            .expect("checked when the library was opened");
        let mut raw = abi::FapFrame::ZERO;
        // SAFETY: a live instance, one call at a time (`&mut self`); the
        // frame is our memory (ABI.md §1, §2).
        let status = unsafe { next_frame(self.instance.as_ptr(), &mut raw) };
        match status {
            FapStatus::OK => {}
            FapStatus::END => return Ok(Pull::End),
            FapStatus::PENDING => return Ok(Pull::Pending),
            status => return Err(self.failure("reading frames", status)),
        }
        // The SDK's conversion keeps every mask bit, so `validate` below
        // refuses bits beyond FAP 68 instead of dropping them unseen.
        let frame = fap_plugin::frame_from_abi(&raw);
        if let Err(e) = frame.validate() {
            return Err(self.invalid(format!(
                "sent an invalid frame at {} us: {e}",
                frame.time_us
            )));
        }
        if let Some(last) = self.last_time_us
            && frame.time_us < last
        {
            return Err(self.invalid(format!(
                "sent frames out of order: {} us after {last} us",
                frame.time_us
            )));
        }
        self.last_time_us = Some(frame.time_us);
        Ok(Pull::Frame(frame))
    }

    fn seek(&mut self, time_us: i64) -> Result<(), SourceError> {
        self.check_poisoned()?;
        let Some(seek) = self.plugin.table.seek else {
            return Err(SourceError::Unsupported("seeking"));
        };
        // SAFETY: a live instance, one call at a time (ABI.md §2).
        let status = unsafe { seek(self.instance.as_ptr(), time_us) };
        match status {
            FapStatus::OK => {
                self.last_time_us = None;
                Ok(())
            }
            status => Err(self.failure("seeking", status)),
        }
    }

    fn audio(&mut self) -> Result<Option<Audio>, SourceError> {
        self.check_poisoned()?;
        let Some(audio) = self.plugin.table.audio else {
            return Ok(None);
        };
        let mut raw = FapAudio::NONE;
        // SAFETY: a live instance, one call at a time; `raw` is ours.
        let status = unsafe { audio(self.instance.as_ptr(), &mut raw) };
        if status != FapStatus::OK {
            return Err(self.failure("audio", status));
        }
        match raw.kind {
            abi::FAP_AUDIO_NONE => Ok(None),
            abi::FAP_AUDIO_WAV_PATH => {
                // SAFETY: the path is plugin memory valid until our next
                // call on the instance (ABI.md §1); we copy it now.
                let bytes = unsafe { raw.wav_path.as_bytes() }
                    .ok_or_else(|| self.invalid("sent a null WAV path".to_owned()))?;
                let path = std::str::from_utf8(bytes)
                    .map_err(|_| self.invalid("sent a WAV path that is not UTF-8".to_owned()))?;
                if path.is_empty() {
                    return Err(self.invalid("sent an empty WAV path".to_owned()));
                }
                Ok(Some(Audio::WavPath(PathBuf::from(path))))
            }
            abi::FAP_AUDIO_PCM_S16 => {
                let (rate, channels, len) = (raw.sample_rate, raw.channels, raw.pcm_len);
                if rate == 0 || channels == 0 || len % usize::from(channels) != 0 {
                    return Err(self.invalid(format!(
                        "sent PCM audio with {rate} Hz, {channels} channels and {len} samples \
                         (rate and channels must be non-zero, samples a multiple of channels)"
                    )));
                }
                let samples = if len == 0 {
                    Vec::new()
                } else if raw.pcm.is_null() {
                    return Err(self.invalid(format!("sent {len} PCM samples at a null pointer")));
                } else {
                    // SAFETY: `len` samples of plugin memory, valid until our
                    // next call on the instance (ABI.md §1); copied now.
                    unsafe { std::slice::from_raw_parts(raw.pcm, len) }.to_vec()
                };
                Ok(Some(Audio::Pcm {
                    sample_rate: rate,
                    channels,
                    samples,
                }))
            }
            kind => Err(self.invalid(format!("sent audio of unknown kind {kind}"))),
        }
    }
}

impl Drop for PluginSource {
    fn drop(&mut self) {
        let destroy = self
            .plugin
            .table
            .destroy
            .expect("checked when the library was opened");
        // SAFETY: destroy is called exactly once per instance, also after a
        // panic (ABI.md §1, §4); the context outlives the call.
        unsafe { destroy(self.instance.as_ptr()) };
        // SAFETY: made by Box::into_raw in `create`; the plugin gave up its
        // pointer to it when destroy returned.
        drop(unsafe { Box::from_raw(self.context.as_ptr()) });
    }
}

impl std::fmt::Debug for PluginSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginSource")
            .field("plugin", &self.plugin.info.id)
            .field("path", &self.plugin.info.path)
            .field("info", &self.info)
            .field("poisoned", &self.poisoned)
            .finish()
    }
}

#[cfg(test)]
mod message_tests {
    use super::*;

    #[test]
    fn a_plugins_message_is_escaped_and_bounded() {
        let text = b"bad \x00 config \x1b[2J\xff";
        let s = FapStr {
            ptr: text.as_ptr(),
            len: text.len(),
        };
        // SAFETY: `s` borrows `text`, alive for the call.
        assert_eq!(unsafe { lossy(s) }, "bad \\0 config \\x1b[2J\\xff");
        let long = vec![b'x'; 10 << 20];
        let s = FapStr {
            ptr: long.as_ptr(),
            len: long.len(),
        };
        // SAFETY: as above.
        let m = unsafe { lossy(s) };
        assert_eq!(m.chars().count(), MAX_PLUGIN_MESSAGE_CHARS + 1);
    }
}
