//! The page of `fascicle view` and the libraries it loads, built into the binary so it works
//! offline: three.js (r182, MIT, `assets/three/`), its OrbitControls, and the app itself.
//!
//! Served, the page's import map points at the server's copies; written with `--html`, the
//! libraries become `data:` URLs in the import map and the scene is embedded, so the one file
//! opens anywhere without a network.

use base64::Engine;

/// The page, with three placeholders: the import map, the app script and the embedded scene.
const INDEX_HTML: &str = include_str!("../../assets/view/index.html");
/// The app (an ES module importing `three` and the orbit controls).
pub const VIEW_JS: &str = include_str!("../../assets/view/view.js");
const THREE_CORE: &str = include_str!("../../assets/three/three.core.min.js");
const THREE_MODULE: &str = include_str!("../../assets/three/three.module.min.js");
const ORBIT_CONTROLS: &str = include_str!("../../assets/three/OrbitControls.js");

const IMPORTMAP: &str = "<!--IMPORTMAP-->";
const APP: &str = "<!--APP-->";
const SCENE: &str = "<!--SCENE-->";

/// The specifier the app imports the orbit controls by.
const CONTROLS_SPECIFIER: &str = "three/addons/controls/OrbitControls.js";

/// The static files the server answers by name: `(body, content type)`.
pub fn asset(name: &str) -> Option<(&'static str, &'static str)> {
    const JS: &str = "text/javascript; charset=utf-8";
    Some(match name {
        "view.js" => (VIEW_JS, JS),
        "three.core.min.js" => (THREE_CORE, JS),
        "three.module.min.js" => (THREE_MODULE, JS),
        "OrbitControls.js" => (ORBIT_CONTROLS, JS),
        _ => return None,
    })
}

fn import_map(three: &str, controls: &str) -> String {
    format!(
        "<script type=\"importmap\">{{\"imports\":{{\"three\":\"{three}\",\
         \"{CONTROLS_SPECIFIER}\":\"{controls}\"}}}}</script>"
    )
}

/// The page as the server sends it: libraries and app loaded from the server, the scene
/// fetched by the app.
pub fn served_html() -> String {
    INDEX_HTML
        .replace(
            IMPORTMAP,
            &import_map("./three.module.min.js", "./OrbitControls.js"),
        )
        .replace(APP, "<script type=\"module\" src=\"./view.js\"></script>")
        .replace(SCENE, "")
}

fn data_url(js: &str) -> String {
    format!(
        "data:text/javascript;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(js)
    )
}

/// JSON safe inside a `<script>` element: no `</` (so `</script>` cannot end it early).
fn script_safe(json: &str) -> String {
    json.replace("</", "<\\/")
}

/// One self-contained page: the libraries as `data:` URLs, the app inline, `scene_json`
/// embedded (the app reads it instead of asking a server; saving and running need one).
pub fn standalone_html(scene_json: &str) -> String {
    let core = data_url(THREE_CORE);
    let module = data_url(&THREE_MODULE.replace("./three.core.min.js", &core));
    let controls = data_url(ORBIT_CONTROLS);
    INDEX_HTML
        .replace(IMPORTMAP, &import_map(&module, &controls))
        .replace(
            APP,
            &format!("<script type=\"module\">{}</script>", script_safe(VIEW_JS)),
        )
        .replace(
            SCENE,
            &format!(
                "<script id=\"scene\" type=\"application/json\">{}</script>",
                script_safe(scene_json)
            ),
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_served_page_loads_everything_from_the_server() {
        let html = served_html();
        assert!(!html.contains("<!--"), "every placeholder is filled");
        assert!(html.contains("\"three\":\"./three.module.min.js\""));
        assert!(html.contains("src=\"./view.js\""));
        assert!(!html.contains("http://") && !html.contains("https://"));
        for name in [
            "view.js",
            "three.core.min.js",
            "three.module.min.js",
            "OrbitControls.js",
        ] {
            assert!(
                asset(name).is_some_and(|(body, _)| !body.is_empty()),
                "{name}"
            );
        }
        assert!(asset("../Cargo.toml").is_none());
    }

    #[test]
    fn the_standalone_page_needs_no_network_and_keeps_the_scene_inside_its_script() {
        let html = standalone_html("{\"title\":\"a</script><b>\"}");
        assert!(html.contains("data:text/javascript;base64,"));
        assert!(!html.contains("./three.core.min.js") && !html.contains("src=\"./view.js\""));
        assert!(html.contains("a<\\/script><b>"));
        // three.module's import of the core became a data URL inside its own data URL.
        let module = THREE_MODULE.replace("./three.core.min.js", &data_url(THREE_CORE));
        assert!(html.contains(&data_url(&module)));
    }
}
