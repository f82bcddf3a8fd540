//! The page's entry points: `start(canvas_id)` opens the app in the canvas (on the
//! experiment the URL's fragment names, if any), `state()` and `load(fragment)` are the
//! page API behind `window.pendulab`, and a panic is shown in the page, not left as a
//! frozen canvas.

use pendulab::app::{launch_from_link, web, PendulabApp};
use wasm_bindgen::prelude::*;

/// Show `text` in the page's message element (`#pendulab-error`).
fn show_in_page(text: &str) {
    if let Some(el) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id("pendulab-error"))
    {
        el.set_text_content(Some(text));
        let _ = el.set_attribute("style", "display: block");
    }
}

/// Open the app in the canvas with id `canvas_id`.
#[wasm_bindgen]
pub async fn start(canvas_id: String) -> Result<(), JsValue> {
    std::panic::set_hook(Box::new(|info| {
        let msg = format!("pendulab stopped: {info}. Reload the page to start again.");
        web_sys::console::error_1(&msg.clone().into());
        show_in_page(&msg);
    }));
    let window = web_sys::window().ok_or("no window")?;
    let document = window.document().ok_or("no document")?;
    let canvas = document
        .get_element_by_id(&canvas_id)
        .ok_or_else(|| format!("no element #{canvas_id} in the page"))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| format!("#{canvas_id} is not a canvas"))?;
    let hash = window.location().hash().unwrap_or_default();
    let launch = launch_from_link(&hash);
    eframe::WebRunner::new()
        .start(
            canvas,
            eframe::WebOptions::default(),
            Box::new(move |cc| {
                cc.egui_ctx.set_fonts(crate::fonts::default_fonts());
                Ok(Box::new(PendulabApp::new(cc, launch)))
            }),
        )
        .await
}

/// `window.pendulab.state()`: `{preset, machine, t, x, status, playing, speed, settings}`
/// as JSON text (the page parses it).
#[wasm_bindgen]
pub fn state() -> String {
    web::PAGE_STATE.with(|s| s.borrow().clone())
}

/// `window.pendulab.load(fragment)`: open a link's fragment without reloading the page.
#[wasm_bindgen]
pub fn load(fragment: String) {
    web::PAGE_LOADS.with(|l| l.borrow_mut().push(fragment));
    web::with_ctx(|ctx| ctx.request_repaint());
}

/// The names of the downloads offered so far (for tests of the page).
#[wasm_bindgen]
pub fn downloads() -> String {
    web::DOWNLOADS.with(|d| serde_json::to_string(&*d.borrow()).unwrap_or_default())
}
