//! Writes a contact sheet of a GIF's foreground masks (development aid).
//! cargo run --release -p wakey-motion --example masks -- IN.gif OUT.png
use wakey_motion::{decode_gif, foreground_mask, DecodeLimits};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let gif = decode_gif(&std::fs::read(&a[1]).expect("read"), &DecodeLimits::default()).expect("decode");
    let (w, h) = (gif.width as usize, gif.height as usize);
    let cols = 5;
    let rows = gif.frames.len().div_ceil(cols);
    let mut sheet = vec![0u8; cols * w * rows * h];
    for f in 0..gif.frames.len() {
        let m = foreground_mask(&gif, f, None).expect("mask");
        println!("frame {f}: {} px", m.count());
        let (ox, oy) = ((f % cols) * w, (f / cols) * h);
        for y in 0..h {
            for x in 0..w {
                let rgba = &gif.frames[f].rgba[(y * w + x) * 4..];
                let g = if m.get(x as i64, y as i64) { 128 + rgba[0] / 2 } else { rgba[0] / 3 };
                sheet[(oy + y) * cols * w + ox + x] = g;
            }
        }
    }
    let file = std::fs::File::create(&a[2]).expect("out");
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), (cols * w) as u32, (rows * h) as u32);
    enc.set_color(png::ColorType::Grayscale);
    enc.write_header().and_then(|mut wr| wr.write_image_data(&sheet)).expect("png");
}
