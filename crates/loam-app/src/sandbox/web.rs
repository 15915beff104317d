//! The sandbox as a web page (wasm32, `web/build.sh`): the same world, panel, tools and overlay
//! as the desktop's, in a canvas that fills the page, on the browser's WebGPU. The simulation
//! and the view share the canvas's device; readbacks complete when the page's event loop runs
//! (nothing waits for the GPU). A world is saved as a download and loaded from a file the user
//! picks (a hidden `<input type="file">`); screenshots are downloads; the autosave is kept in
//! the browser's local storage; recordings are the desktop's only. The page's `#status` element
//! shows what the overlay shows, for scripts.

use std::cell::RefCell;

use wasm_bindgen::closure::Closure;
use wasm_bindgen::JsCast;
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
    prepare_load_input();
    let event_loop = match EventLoop::new() {
        Ok(l) => l,
        Err(e) => {
            set_status(&format!("error: no event loop: {e}"));
            return;
        }
    };
    event_loop.spawn_app(app::App::new(Settings::default(), true, None, None));
}

/// The id of the page's file input for Load.
const LOAD_INPUT: &str = "loam-load";

thread_local! {
    /// A world file the user picked and the page has read: its name and bytes.
    static PICKED: RefCell<Option<(String, Vec<u8>)>> = const { RefCell::new(None) };
}

/// The file the user picked for Load, once the page has read it.
pub fn take_picked_file() -> Option<(String, Vec<u8>)> {
    PICKED.with(|p| p.borrow_mut().take())
}

/// Asks the user for a world file to load (the browser's file dialog); what they pick is read
/// by the page and handed over by [`take_picked_file`].
pub fn pick_world_file() -> Result<(), String> {
    load_input()?.click();
    Ok(())
}

/// The page's hidden file input for Load (made on first use, with its listener), so that a
/// script can also give it a file.
fn load_input() -> Result<web_sys::HtmlInputElement, String> {
    let document = web_sys::window().and_then(|w| w.document()).ok_or("the page has no document")?;
    if let Some(el) = document.get_element_by_id(LOAD_INPUT) {
        return el.dyn_into::<web_sys::HtmlInputElement>().map_err(|_| format!("#{LOAD_INPUT} is not an input"));
    }
    let js = |e: wasm_bindgen::JsValue| format!("{e:?}");
    let input: web_sys::HtmlInputElement = document.create_element("input").map_err(js)?.dyn_into().map_err(|_| "not an input")?;
    input.set_type("file");
    input.set_id(LOAD_INPUT);
    input.set_accept(".loam");
    input.style().set_property("display", "none").map_err(js)?;
    let target = input.clone();
    let changed = Closure::<dyn FnMut()>::new(move || {
        let Some(file) = target.files().and_then(|f| f.get(0)) else { return };
        // Picking the same file again is a change too.
        target.set_value("");
        let name = file.name();
        wasm_bindgen_futures::spawn_local(async move {
            match wasm_bindgen_futures::JsFuture::from(file.array_buffer()).await {
                Ok(buffer) => {
                    let bytes = js_sys::Uint8Array::new(&buffer).to_vec();
                    log::info!("read {name} ({} KiB)", bytes.len().div_ceil(1024));
                    PICKED.with(|p| *p.borrow_mut() = Some((name, bytes)));
                }
                Err(e) => log::error!("cannot read {name}: {e:?}"),
            }
        });
    });
    input.add_event_listener_with_callback("change", changed.as_ref().unchecked_ref()).map_err(js)?;
    // The listener lives as long as the page.
    changed.forget();
    document.body().ok_or("the page has no body")?.append_child(&input).map_err(js)?;
    Ok(input)
}

/// Makes the page's file input for Load now, so that a script finds it before the first Load.
pub fn prepare_load_input() {
    if let Err(e) = load_input() {
        log::warn!("no file input for Load: {e}");
    }
}

/// Where the page keeps its autosave (the panel names it).
pub const AUTOSAVE_PLACE: &str = "the browser's storage (loam.autosave)";
const AUTOSAVE_KEY: &str = "loam.autosave";
const AUTOSAVE_AT_KEY: &str = "loam.autosave.at";

fn storage() -> Result<web_sys::Storage, String> {
    web_sys::window().and_then(|w| w.local_storage().ok().flatten()).ok_or_else(|| "the page has no local storage".into())
}

/// Keeps a world file's bytes as the page's autosave, with the time, in the browser's local
/// storage (one character a byte: storage holds strings).
pub fn store_autosave(bytes: &[u8]) -> Result<(), String> {
    let s = storage()?;
    let text: String = bytes.iter().map(|&b| char::from(b)).collect();
    s.set_item(AUTOSAVE_KEY, &text).map_err(|e| format!("the browser's storage refused {} KiB: {e:?}", bytes.len().div_ceil(1024)))?;
    s.set_item(AUTOSAVE_AT_KEY, &js_sys::Date::now().to_string()).map_err(|e| format!("{e:?}"))
}

/// The page's autosave, when one is kept.
pub fn stored_autosave() -> Option<Vec<u8>> {
    let text = storage().ok()?.get_item(AUTOSAVE_KEY).ok()??;
    text.chars().map(|c| u8::try_from(u32::from(c)).ok()).collect()
}

/// How long ago the page's autosave was written, when one is kept.
pub fn stored_autosave_age() -> Option<web_time::Duration> {
    let s = storage().ok()?;
    s.get_item(AUTOSAVE_KEY).ok()??;
    let at: f64 = s.get_item(AUTOSAVE_AT_KEY).ok()??.parse().ok()?;
    Some(web_time::Duration::from_secs_f64(((js_sys::Date::now() - at) / 1e3).max(0.0)))
}

/// Hands `bytes` to the browser as a download named `name`.
pub fn download(name: &str, bytes: &[u8], mime: &str) -> Result<(), String> {
    let js = |e: wasm_bindgen::JsValue| format!("{e:?}");
    let document = web_sys::window().and_then(|w| w.document()).ok_or("the page has no document")?;
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options).map_err(js)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(js)?;
    let a: web_sys::HtmlAnchorElement = document.create_element("a").map_err(js)?.dyn_into().map_err(|_| "not an anchor")?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    web_sys::Url::revoke_object_url(&url).map_err(js)?;
    Ok(())
}

/// Writes `text` into the page's `#status` element, when it has one.
pub fn set_status(text: &str) {
    if let Some(el) = web_sys::window().and_then(|w| w.document()).and_then(|d| d.get_element_by_id("status")) {
        el.set_text_content(Some(text));
    }
}
