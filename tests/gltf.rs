//! glTF output: the container is well formed, texture coordinates are the paper's, and the tangent-space normal
//! texture agrees with the geometry (a smooth analytic surface gives a flat (0, 0, 1) texture: texel placement,
//! orientation and tangent frames all line up). The Khronos validator checks the files in CI (`.ci/run`).
#![cfg(feature = "gltf")]

use gimcodec::analytic::Shape;
use gimcodec::export::Gltf;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};

mod common;

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize
}

/// JSON text and BIN chunk of a .glb.
fn split_glb(glb: &[u8]) -> (String, &[u8]) {
    assert_eq!(&glb[..4], b"glTF");
    assert_eq!(u32_at(glb, 4), 2);
    assert_eq!(u32_at(glb, 8), glb.len());
    let jl = u32_at(glb, 12);
    assert_eq!(&glb[16..20], b"JSON");
    assert_eq!(jl % 4, 0);
    let json = String::from_utf8(glb[20..20 + jl].to_vec()).unwrap();
    let bl = u32_at(glb, 20 + jl);
    assert_eq!(&glb[24 + jl..28 + jl], b"BIN\0");
    assert_eq!(28 + jl + bl, glb.len());
    (json, &glb[28 + jl..])
}

/// The number after `"key":` following position `from` in `json`.
fn number_after(json: &str, from: usize, key: &str) -> usize {
    let at = from + json[from..].find(&format!("\"{key}\":")).unwrap() + key.len() + 3;
    json[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect::<String>()
        .parse()
        .unwrap()
}

#[test]
fn smooth_surfaces_give_a_flat_tangent_space_texture_at_every_level() {
    for s in [Shape::Torus, Shape::Sphere, Shape::Tube] {
        let (image, sideband) = s.geometry_image(129).unwrap();
        let normals = s.normal_map(256, 8).unwrap();
        let input = EncodeInput {
            sideband: Some(&sideband),
            normal_map: Some(&normals),
            ..EncodeInput::new(&image)
        };
        let file = encode(&input, &EncodeOptions::at(Rate::Lossless)).unwrap();
        let d = decode(&file, &DecodeOptions::default()).unwrap();
        let surface = d.surface(true);
        for k in [0, 2] {
            let level = surface.level(k).unwrap();
            let glb = Gltf::new(&level, d.normal_map.as_ref()).unwrap().to_glb();
            let (json, bin) = split_glb(&glb);
            let images = json.find("\"images\"").unwrap();
            let view = number_after(&json, images, "bufferView");
            let views = json.find("\"bufferViews\"").unwrap();
            let mut at = views;
            for _ in 0..view {
                at += json[at..].find("},{").unwrap() + 2;
            }
            let (offset, length) = (
                number_after(&json, at, "byteOffset"),
                number_after(&json, at, "byteLength"),
            );
            let png = image::load_from_memory(&bin[offset..offset + length])
                .unwrap()
                .to_rgb8();
            assert_eq!(png.dimensions(), (256, 256));
            let mut worst = 0f64;
            let mut sum = 0f64;
            for p in png.pixels() {
                let v = p.0.map(|c| f64::from(c) / 255.0 * 2.0 - 1.0);
                let angle = (v[2] / (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                    .clamp(-1.0, 1.0)
                    .acos();
                worst = worst.max(angle.to_degrees());
                sum += angle.to_degrees();
            }
            let mean = sum / (256.0 * 256.0);
            // At level 2 (33²) the flat triangles are further from the true normals, which the texture restores.
            let bound = if k == 0 { 2.0 } else { 8.0 };
            assert!(
                mean < bound,
                "{s:?} level {k}: mean {mean:.2}°, worst {worst:.2}°"
            );
            // The .gltf form is the same asset with the buffer inline.
            let text = Gltf::new(&level, d.normal_map.as_ref())
                .unwrap()
                .to_gltf_json();
            assert!(text.contains("data:application/octet-stream;base64,"));
        }
    }
}

#[test]
fn texture_coordinates_put_grid_corners_on_texel_centres() {
    let surface = common::coded_surface(Shape::Torus, 33, Rate::Full);
    let level = surface.level(0).unwrap();
    let mut uv = vec![0f32; 2 * level.vertex_count()];
    level.write_texcoords(64, &mut uv).unwrap();
    assert_eq!(&uv[..2], &[0.5 / 64.0, 0.5 / 64.0]);
    let last = uv.len() - 2;
    assert_eq!(&uv[last..], &[63.5 / 64.0, 63.5 / 64.0]);
    // Sample (16, 0) maps to texel 31.5 of 63: half-way.
    assert!((uv[2 * 16] - 32.0 / 64.0).abs() < 1e-6);
    assert!(
        level.write_texcoords(64, &mut uv[1..]).is_err(),
        "a wrong-sized buffer is refused"
    );
}
