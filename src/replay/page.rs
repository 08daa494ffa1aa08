//! The page: `web/replay.html` with `web/replay.css`, `web/replay.js` and
//! the data inlined (embedded at build time, so the binary carries them).

use serde_json::Value;

const TEMPLATE: &str = include_str!("web/replay.html");
const STYLE: &str = include_str!("web/replay.css");
const SCRIPT: &str = include_str!("web/replay.js");

/// The page with `data` inline.
pub(super) fn html(data: &Value) -> String {
    // `<` only occurs inside JSON strings, where `\u003c` means the same:
    // no text of the data can close the script element.
    let json = serde_json::to_string(data)
        .expect("a JSON value serialises")
        .replace('<', "\\u003c");
    let (head, rest) = TEMPLATE
        .split_once("{{style}}")
        .expect("template has {{style}}");
    let (mid, rest) = rest.split_once("{{data}}").expect("template has {{data}}");
    let (mid2, tail) = rest
        .split_once("{{script}}")
        .expect("template has {{script}}");
    let mut s = String::with_capacity(TEMPLATE.len() + STYLE.len() + SCRIPT.len() + json.len());
    for part in [head, STYLE, mid, &json, mid2, SCRIPT, tail] {
        s.push_str(part);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_code_cannot_close_its_own_script_element() {
        assert!(!SCRIPT.to_ascii_lowercase().contains("</script"));
        assert!(!STYLE.to_ascii_lowercase().contains("</style"));
        // No network: no URL the browser would fetch.
        for text in [TEMPLATE, STYLE, SCRIPT] {
            assert!(!text.contains("http://") && !text.contains("https://"));
        }
    }

    #[test]
    fn data_text_stays_data() {
        let page = html(&serde_json::json!({"description": "</script><script>alert(1)"}));
        assert_eq!(
            page.matches("</script>").count(),
            TEMPLATE.matches("</script>").count()
        );
        assert!(page.contains("\\u003c/script>\\u003cscript>alert(1)"));
    }
}
