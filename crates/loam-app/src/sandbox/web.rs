//! The sandbox as a web page (wasm32, `web/build.sh`): the same world, panel, tools and overlay
//! as the desktop's, in a canvas that fills the page, on the browser's WebGPU. The simulation
//! and the view share the canvas's device; readbacks complete when the page's event loop runs
//! (nothing waits for the GPU); world files, autosave, screenshots and recordings are the
//! desktop's only. The page's `#status` element shows what the overlay shows, for scripts.

use winit::event_loop::EventLoop;
use winit::platform::web::EventLoopExtWebSys;

use super::{app, Settings};

/// Logs to the browser's console.
struct ConsoleLog;

impl log::Log for ConsoleLog {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Info && (m.target().starts_with("loam") || m.level() <= log::Level::Warn)
    }

    fn log(&self, r: &log::Record<'_>) {
        if self.enabled(r.metadata()) {
            let line = format!("{}: {}", r.target(), r.args());
            match r.level() {
                log::Level::Error => web_sys::console::error_1(&line.into()),
                log::Level::Warn => web_sys::console::warn_1(&line.into()),
                _ => web_sys::console::log_1(&line.into()),
            }
        }
    }

    fn flush(&self) {}
}

static LOGGER: ConsoleLog = ConsoleLog;

/// Starts the sandbox in the page (its `main`); returns at once, the browser runs the loop.
pub fn start() {
    let _ = log::set_logger(&LOGGER).map(|()| log::set_max_level(log::LevelFilter::Info));
    std::panic::set_hook(Box::new(|info| {
        // The JS stack names the wasm functions (a panic in a page has no other backtrace).
        let error = js_sys::Error::new("");
        let stack = js_sys::Reflect::get(&error, &"stack".into()).ok().and_then(|s| s.as_string()).unwrap_or_default();
        web_sys::console::error_1(&format!("loam panicked: {info}\n{stack}").into());
        set_status(&format!("error: {info}\n{stack}"));
    }));
    let event_loop = match EventLoop::new() {
        Ok(l) => l,
        Err(e) => {
            set_status(&format!("error: no event loop: {e}"));
            return;
        }
    };
    event_loop.spawn_app(app::App::new(Settings::default(), true, None, None));
}

/// Writes `text` into the page's `#status` element, when it has one.
pub fn set_status(text: &str) {
    if let Some(el) = web_sys::window().and_then(|w| w.document()).and_then(|d| d.get_element_by_id("status")) {
        el.set_text_content(Some(text));
    }
}
