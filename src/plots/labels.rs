//! Label placement: text beside its anchor (a start marker, a formation
//! instant) without covering another label or a marker.
//!
//! Greedy, in the order given: each label takes the first free place among
//! eight around its anchor (up-right first, where the start numbers always
//! sat), then the same eight twice, three times … as far, up to
//! [`RINGS`]; a label with no free place takes the first (overlap is then
//! unavoidable at this scale, and the label is still drawn). Everything in
//! backend pixels, y down.

/// How many rings of candidate places a label tries.
pub const RINGS: i32 = 6;

/// Gap (px) between an anchor and its label.
const GAP: i32 = 7;

/// An axis-aligned box in pixels: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelBox {
    /// Left edge.
    pub x: i32,
    /// Top edge.
    pub y: i32,
    /// Width.
    pub w: i32,
    /// Height.
    pub h: i32,
}

impl PixelBox {
    /// Whether the two boxes share any pixel.
    pub fn overlaps(&self, o: &PixelBox) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }

    /// The square of half-width `r` about `(x, y)`: a marker's footprint.
    pub fn around((x, y): (i32, i32), r: i32) -> Self {
        Self {
            x: x - r,
            y: y - r,
            w: 2 * r + 1,
            h: 2 * r + 1,
        }
    }
}

/// The top-left offsets (from the anchor) of a `w × h` label's places on
/// ring `k` (1 = next to the anchor).
fn places(w: i32, h: i32, k: i32) -> [(i32, i32); 8] {
    let g = GAP * k;
    [
        (g, -h - g + 4),
        (g, g - 1),
        (-w - g, -h - g + 4),
        (-w - g, g - 1),
        (g + 2, -h / 2),
        (-w - g - 2, -h / 2),
        (-w / 2, -h - g - 2),
        (-w / 2, g + 2),
    ]
}

/// Top-left offsets for labels of `sizes` at `anchors`, in order, so that
/// no label covers one placed before it or any of `obstacles` (markers).
pub fn place(
    anchors: &[(i32, i32)],
    sizes: &[(i32, i32)],
    obstacles: &[PixelBox],
) -> Vec<(i32, i32)> {
    let mut placed: Vec<PixelBox> = Vec::with_capacity(anchors.len());
    let mut out = Vec::with_capacity(anchors.len());
    for (&(ax, ay), &(w, h)) in anchors.iter().zip(sizes) {
        let at = |(dx, dy): (i32, i32)| PixelBox {
            x: ax + dx,
            y: ay + dy,
            w,
            h,
        };
        let free = |b: &PixelBox| !placed.iter().chain(obstacles).any(|o| o.overlaps(b));
        let first = places(w, h, 1)[0];
        let chosen = (1..=RINGS)
            .flat_map(|k| places(w, h, k))
            .find(|&d| free(&at(d)))
            .unwrap_or(first);
        placed.push(at(chosen));
        out.push(chosen);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxes(anchors: &[(i32, i32)], sizes: &[(i32, i32)], offs: &[(i32, i32)]) -> Vec<PixelBox> {
        anchors
            .iter()
            .zip(sizes)
            .zip(offs)
            .map(|((&(x, y), &(w, h)), &(dx, dy))| PixelBox {
                x: x + dx,
                y: y + dy,
                w,
                h,
            })
            .collect()
    }

    fn disjoint(b: &[PixelBox], obstacles: &[PixelBox]) -> bool {
        b.iter().enumerate().all(|(i, x)| {
            b[i + 1..].iter().all(|y| !x.overlaps(y)) && obstacles.iter().all(|o| !x.overlaps(o))
        })
    }

    #[test]
    fn a_lone_label_sits_up_right_of_its_anchor() {
        let offs = place(&[(100, 100)], &[(9, 15)], &[]);
        assert_eq!(offs, vec![(7, -18)]);
    }

    /// The starts of remus/survey as its trajectory plot draws them (five
    /// followers within 30 px, the leader's "t = 0 s" beside them): every
    /// label clear of the others and of every start marker.
    #[test]
    fn the_remus_survey_start_labels_do_not_overlap() {
        let starts = [(560, 644), (560, 660), (549, 635), (549, 666), (544, 651)];
        let mut anchors = starts.to_vec();
        anchors.push((570, 651));
        let mut sizes = vec![(9, 15); 5];
        sizes.push((44, 13));
        let markers: Vec<PixelBox> = anchors.iter().map(|&p| PixelBox::around(p, 5)).collect();
        let offs = place(&anchors, &sizes, &markers);
        assert!(
            disjoint(&boxes(&anchors, &sizes, &offs), &markers),
            "{offs:?}"
        );
    }

    /// Thirty starts on a 12-px grid (the densest fleet that gets numbers):
    /// still no two labels overlap.
    #[test]
    fn thirty_close_labels_find_free_places() {
        let anchors: Vec<(i32, i32)> = (0..30)
            .map(|k| (300 + 12 * (k % 6), 300 + 12 * (k / 6)))
            .collect();
        let sizes: Vec<(i32, i32)> = (0..30).map(|k| (if k < 9 { 9 } else { 18 }, 15)).collect();
        let offs = place(&anchors, &sizes, &[]);
        assert!(disjoint(&boxes(&anchors, &sizes, &offs), &[]), "{offs:?}");
    }

    #[test]
    fn boxes_overlap_only_when_they_share_a_pixel() {
        let a = PixelBox {
            x: 0,
            y: 0,
            w: 10,
            h: 10,
        };
        assert!(a.overlaps(&PixelBox {
            x: 9,
            y: 9,
            w: 5,
            h: 5
        }));
        assert!(!a.overlaps(&PixelBox {
            x: 10,
            y: 0,
            w: 5,
            h: 5
        }));
        assert!(!a.overlaps(&PixelBox {
            x: 0,
            y: 10,
            w: 5,
            h: 5
        }));
    }
}
