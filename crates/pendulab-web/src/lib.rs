//! pendulab in the browser: `start` opens the app in a canvas of the page, and the page
//! API `window.pendulab` (`state()`, `load(fragment)`) reads and steers it. Everything
//! here exists only on `wasm32`; on other targets this crate is empty.

#[cfg(target_arch = "wasm32")]
mod fonts;
#[cfg(target_arch = "wasm32")]
mod web;
