//! Heatmaps as rasters: a PNG encoder for RGB buffers (the `png` crate),
//! and the step that swaps an SVG's placeholder rectangle for an
//! `<image>` holding the PNG, so a 100 x 100 PDF is one embedded picture
//! rather than thousands of rectangles with seams between them.

use plotters::style::RGBColor;

use super::PlotError;

/// One embedded picture: the placeholder's fill colour, and the PNG.
#[derive(Debug, Clone)]
pub struct Raster {
    pub marker: RGBColor,
    pub png: Vec<u8>,
}

/// The placeholder colour of raster `i` of a figure: colours no figure
/// draws otherwise.
pub fn marker(i: usize) -> RGBColor {
    RGBColor(1, 254, (i % 250) as u8 + 3)
}

/// `rgb` (`w * h * 3` bytes, rows top-down) as a PNG file.
pub fn png_rgb(w: u32, h: u32, rgb: &[u8]) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(|e| PlotError(format!("PNG: {e}")))?;
        writer.write_image_data(rgb).map_err(|e| PlotError(format!("PNG: {e}")))?;
    }
    Ok(out)
}

/// The value of attribute `name` in one SVG tag.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

/// `svg` with each raster's placeholder `<rect>` replaced by an `<image>`
/// of the same place and size. A placeholder that is missing is an error:
/// the heatmap would silently be gone.
pub fn embed(svg: &str, rasters: &[Raster]) -> Result<String, PlotError> {
    let mut out = svg.to_owned();
    for r in rasters {
        let RGBColor(cr, cg, cb) = r.marker;
        let fill = format!("fill=\"#{cr:02X}{cg:02X}{cb:02X}\"");
        let at = out.find(&fill).ok_or_else(|| PlotError(format!("no placeholder {fill} for a heatmap")))?;
        let start = out[..at].rfind("<rect").ok_or_else(|| PlotError("placeholder is not a rect".into()))?;
        let end = at + out[at..].find("/>").ok_or_else(|| PlotError("unclosed placeholder".into()))? + 2;
        let tag = &out[start..end];
        let (x, y, w, h) = (attr(tag, "x"), attr(tag, "y"), attr(tag, "width"), attr(tag, "height"));
        let (Some(x), Some(y), Some(w), Some(h)) = (x, y, w, h) else {
            return Err(PlotError(format!("placeholder without a place: {tag}")));
        };
        let image = format!(
            "<image x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" preserveAspectRatio=\"none\" style=\"image-rendering:pixelated;image-rendering:crisp-edges\" href=\"data:image/png;base64,{}\"/>",
            crate::export::foxglove::base64(&r.png)
        );
        out.replace_range(start..end, &image);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_placeholder_becomes_an_image() {
        let svg = "<svg><rect x=\"10\" y=\"20\" width=\"30\" height=\"40\" opacity=\"1\" fill=\"#01FE03\" stroke=\"none\"/><circle/></svg>";
        let png = png_rgb(2, 1, &[255, 0, 0, 0, 0, 255]).unwrap();
        assert!(png.starts_with(b"\x89PNG"));
        let out = embed(svg, &[Raster { marker: marker(0), png }]).unwrap();
        assert!(out.starts_with("<svg><image x=\"10\" y=\"20\" width=\"30\" height=\"40\""), "{out}");
        assert!(out.ends_with("<circle/></svg>"));
        assert!(embed(svg, &[Raster { marker: marker(1), png: vec![] }]).is_err());
    }
}
