#!/usr/bin/env python3
"""Writes the seed corpus of one fuzz target into a directory (the build
dir, nothing committed):  make-corpus.py NAME OUTDIR [--epirect CLI]

Byte-decoded targets (remap, fundamental, rectify) get fixed pseudo-random
byte strings, one per mode the target's first bytes select; matches gets
small match files (good, commented, malformed); png gets PNGs of every
colour type and depth, written here with zlib; jpeg gets JPEGs that the
CLI (--epirect) converts from those PNGs; calib gets OpenCV and ROS
calibration files, single and in pairs. Same seeds every run."""
import random
import struct
import subprocess
import sys
import tempfile
import zlib
from pathlib import Path


def byte_seeds(out, name, modes, length):
    rng = random.Random(name)
    for mode in range(modes):
        for k in range(3):
            data = bytes([mode]) + bytes(rng.randrange(256) for _ in range(length))
            (out / f"{name}-{mode}-{k}").write_bytes(data)


def remap_found_seeds(out):
    """Inputs of past findings, decoded as fuzz_remap.c reads them: GRAY8,
    64x48 source and output, constant border, fill 9, raw-double H, scale 1.
    extreme-h: H = diag(1e-200, 1e-200, 1e200) (entries spanning 1e400),
    whose inverse overflowed to NaN positions in an OK plan.
    one-row-inf: an 18x1 output whose H^-1 v coefficient, scaled by 1 / max w,
    overflowed to inf (times v = 0: NaN positions, all clamped, in an OK
    plan)."""
    import base64
    head = bytes([0, 0, 63, 47, 0, 63, 47, 1, 9, 9, 9, 9, 0, 3, 3])
    h = [1e-200, 0, 0, 0, 1e-200, 0, 0, 0, 1e200]
    (out / "remap-extreme-h").write_bytes(
        head + b"".join(struct.pack(">d", x) for x in h) + bytes(16))
    (out / "remap-one-row-inf").write_bytes(base64.b64decode(
        "BJ4BAOBhAABPnP////////8LmRMEfwbaln7KgPigYjjE/ahNF8AsLnild64noGo4xP2oTRfALC54pXeuJ7gS/v8fnv//qXYdaECRb2Xv"))


def fundamental_found_seeds(out):
    """planar-thin: an exact scene in a 206x16 image with f = 62 px, which
    one homography explains within 3.2 px; EPR_ERR_PLANAR is right there
    (the target's exact-scene property now knows it). plane-dominated,
    false-planar: exact scenes (206x16, image 0 at a fifth and a ninth of
    image 1's scale) refused as repeated patterns by the echo test.
    refine-rank3: duplicated raw matches where a raw 7-point model of rank
    3 was returned OK (its refinement raised the cost 100-fold).
    refine-floor: an exact fit whose refinement moved the RMS by rounding
    (6.3e-12 to 7.8e-12 px at 1065 px coordinates). rank1-8point: raw
    matches, 31 of them one duplicated point, whose 8-point F of rank 1 was
    returned OK. refine-near-rank1: raw matches whose F (sigma_2 = 1e-10
    sigma_1) its refinement made worse (2.48e-6 to 2.60e-6 px).
    moved-far: an exact scene moved far from the origin whose 8-point fit
    a rank test on the pixel F alone refuses (found by the target's moved
    check with the equilibration of epr_fundamental_epipoles removed).
    tiny-threshold: an exact scene fitted OK to 8.7e-14 px RMS with a
    1.8e-128 px threshold, which the target's "explains every match" check
    (RMS below 1% of the threshold) called wrong: the check now allows the
    rounding floor. moved-8: 8 exact matches 3 px apart moved to 9.5e5 px,
    whose fit is 6.4e-5 px off there (the input's rounding amplified): the
    moved check wants exactness from 16 matches only. refine-renorm: raw
    matches whose near-rank-1 F the refinement "improved" by its own
    measure while the F it returned measures worse (2.39e-6 to 2.83e-6 px)."""
    import base64
    (out / "fundamental-planar-thin").write_bytes(base64.b64decode(
        "Aet9AAAAAAAAAAAAAAAAAAAAAAAAAAAAAABr3d1esxwgAkmsdFni79KlQG+s/wkAAAAAAAB0WeLv8qVAb3Ns"
        "GRQjs4A7eR3LIbn87JdeRjOoV/QlB+Zm01t9zG1AnsgRAdPIPINjaCKH+tEQNC6oZHGO4hbMHceObjVU6VgFGVQ="))
    # exact scenes refused as planar by the echo test (fixed: the segment control)
    (out / "fundamental-plane-dominated").write_bytes(base64.b64decode("Aet9AAAAAAAAAAAAAAAAa93dXrO2Ns+B5HNzc3Nzc3Nzc3Nzc3Nzc3Nzc3NXfXYUdouLS5xfFRQa0qBuuRlfBQAAAK+ABYWdINwUG7K6tjbPgeRzc3Nzc3Nzc3Nzc3Nzc3Nzc3Nzc3Nzc3Nzc3M1VOlYBRlU"))
    (out / "fundamental-false-planar").write_bytes(base64.b64decode("Aet9AAAAAAAAAAJJrHRZ4u/SpUBvc2wZFCOzgHnD8i/Grl5VQnWozMInC7vQCgDlzzlGAo4OPjv+AAAAAAAAAAAAAAAAAAAAAGvd3V6zHCDi75ZFktDyAkmsdKHnWaE="))
    # "refinement never raises the cost": a rank-3 F returned OK; the RMS floor
    (out / "fundamental-refine-rank3").write_bytes(base64.b64decode(
        "ABWRMycAu1lZWVkYGBgYGOjn5+fn5+flGBgYGBgYGBgYGBhZWVlZWVlZWVlZWVlZWVlZWVlZWVlZWVkYGBgWGBgY"
        "GBgYGBgrGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBhZWVlZWVlZWVlZWVlZWVlZWVlZFTESV6tsGyxu"
        "zcB/WQUfD3+WzaAA8y+15PlSB5/0s7A0bV0GSSQ="))
    (out / "fundamental-refine-floor").write_bytes(base64.b64decode(
        "ABWRWbsVMRI3KSjWYkNLK7FtuC/4i4xbk/8YGBgYGBgYGE+w6ufn5xgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgY"
        "GBgYGBgYOhgYGBgYGBgYiLXWYkNLK7FtuC/4i4xbGBgYGBgYGBhPsBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgY"
        "GBgYGBgYGBgYGBgYGBgYGBgYGBgYFhYWFhawGBRfGEdp4k8="))
    (out / "fundamental-refine-near-rank1").write_bytes(base64.b64decode(
        "ABWRMycAuwhZ69eRcVIbAJbGKQ2JWa43+FQNnzll0Ppu2wAAAAAAAAAAAAAAlwAAgKHo5/fn5wDnAAAAAAAAAMYp"
        "DYlZrjf4VA2fOWXQ+m7blwAAgKHo5/fn5+cAAAAAAAAAAAAAAP///////////////////////wAAAAAAAAAAAAAA"
        "AAAAAFlZWVlZWT9ZWVlZWVlZWRgYGBYYGBgYGBgYGCsYGBgYGBgYGBgYGBhgGBgYGBgYGBgYGBgYGBgYGBgYGFlZ"
        "WVlZWVlZWVlZWVlZWVlZWVkYGBgYGBgYKxgYGBgYGBgYGBgYGBgYL7Xk+VIHn/SzsDRtXQZJAA=="))
    (out / "fundamental-rank1-8point").write_bytes(base64.b64decode(
        "ABWRWbsVMRI3KSjWYkNLK7FtuC/4i4xbk/8YGBgYGBgYGE+w6ufn5xgYGBgYGBgYGBgYGBgYGE+wGBgYGBgYGBgY"
        "GBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgYGBgWFhYWFrAYFF8YR2niTw=="))
    (out / "fundamental-moved-far").write_bytes(base64.b64decode(
        "Aes7CP/Ja6DnNUWiPDn0LAXTMCsOP9yWc9GQxAfradcqKstfHH7k0mmB0VrIiljw2pip6lZPhY/U43csA0zqYjDH"
        "ZlH8Ohe0d5/pkvbZw/Ivxq5eVUJ1qMzCJwu70AoA5c85RgKODj47/pZFktCh56EYPpvhf1sf4+oab3mz2aNiwVsY"
        "3yJCfGyUd8Mp59a5lq1Fk/VLJzSXVZ+hjOWqQ8W0Ag2ziP0oEPdBXPD/DpHVrADxFtGRMZ1aONePK+JSdsVR33sI"
        "w1HTuvnTEns+TIlNAyqfflxwWR0Fe9ogHAFMPinnyJ4="))
    (out / "fundamental-tiny-threshold").write_bytes(base64.b64decode(
        "AQNnYnACj5qdv2DrfQAAAAAAAAAAAAAAAGvd3V6ztjbPgeRzc3Nzc3Nzc3Nzc3Nzc6XcJWlzikWhiyZSN8O2wXQe"
        "BgH2u/uUc3Nzc3NKQOxXfSgrdg=="))
    (out / "fundamental-moved-8").write_bytes(base64.b64decode(
        "AesB630AAAAiAAAA////ADwUHEL9AAAAAAAAAP//AAAAAAAAAAT/////AAAAAAAAAAX//wAgAAAAAANne2d9ng=="))
    (out / "fundamental-refine-renorm").write_bytes(base64.b64decode(
        "ABWRMycAuwhZ69eRcVIbAJbGKQ2JWa43+FQNnzll0Ppu2wAAAAAAAAAAAAAAlwCAoejn9+fnKQDnAAAAAAAAAMYp"
        "DYlZrjf4VA2fOWXQ+m7blwAAgKHo5/fn5+cAAAAAAAAAAAAAAP///////////////////////wAAGBgYGCsYGBgY"
        "GBgYGBgYGBhgGBgYGBgYGBgYGBgYGBgYGBgYGFlZWVlZWVlZWVlZWVlZWVlZWVkYGBgYGBgYKxgYGBgYGBgYGBgY"
        "GBgYL7WyiQiTDmGzsDRtXQZJAA=="))


def matches_seeds(out):
    rng = random.Random(7)
    lines = [f"{rng.uniform(0, 639):.3f} {rng.uniform(0, 479):.3f} "
             f"{rng.uniform(0, 639):.3f} {rng.uniform(0, 479):.3f}" for _ in range(12)]
    (out / "good").write_text("\n".join(lines) + "\n")
    (out / "comments").write_text("# x0 y0 x1 y1\n\n1 2 3 4\n  5.5 6e0 7 8  \n# end")
    (out / "bad").write_text("1 2 3\n1 2 3 4 5\nnan 1 2 3\n0x10 1 2 3\n1e400 1 2 3\n")
    (out / "edge").write_text("-0.5 -0.5 1.5 1.5\n-2.5 1 1 1\n" + "9" * 4090 + " 1 1 1\n")


def calib_seeds(out):
    """OpenCV FileStorage files as stereo_calib writes them; a NUL byte
    separates the files of one input (fuzz_calib.c)."""
    def mat(key, rows, cols, data):
        return (f"{key}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n"
                f"   data: [ {', '.join(repr(float(x)) for x in data)} ]\n")
    head = "%YAML:1.0\n---\n"
    K = [500, 0, 320, 0, 500, 240, 0, 0, 1]
    intr = head + mat("M1", 3, 3, K) + mat("D1", 1, 5, [0.1, -0.05, 0, 0, 0.01]) + \
        mat("M2", 3, 3, K) + mat("D2", 1, 5, [0.1, -0.05, 0, 0, 0.01])
    extr = head + mat("R", 3, 3, [1, 0, 0, 0, 1, 0, 0, 0, 1]) + mat("T", 3, 1, [-0.1, 0, 0])
    fish = head + "distortion_model: fisheye\n" + mat("M1", 3, 3, K) + mat("D1", 1, 4, [0.1, 0.01, 0, 0])
    single = head + "image_width: 640\nimage_height: 480\n" + mat("camera_matrix", 3, 3, K) + \
        mat("distortion_coefficients", 5, 1, [0, 0, 0, 0, 0])
    plain = head + "M1: [ 500, 0, 320, 0, 500, 240, 0, 0, 1 ]\nD1: [ 0, 0, 0, 0, 0, 0, 0, 0 ]\n"
    (out / "stereo").write_bytes((intr + "\0" + extr).encode())
    (out / "intrinsics").write_text(intr)
    (out / "fisheye").write_text(fish)
    (out / "single").write_text(single)
    (out / "plain").write_text(plain)
    (out / "twice").write_bytes((intr + "\0" + intr).encode())
    (out / "broken").write_text(head + "M1: [ 1, 0, 0\nD1: 3\n")
    ros = ("image_width: 640\nimage_height: 480\ncamera_name: {0}\n" +
           "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 319.5, 0, 501, 239.5, 0, 0, 1]\n" +
           "distortion_model: {1}\ndistortion_coefficients:\n  rows: 1\n  cols: {2}\n  data: [{3}]\n" +
           "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [{4}]\n" +
           "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [480, 0, 320, {5}, 0, 480, 240, 0, 0, 0, 1, 0]\n")
    rot = "0.99875026039496628, 0, 0.049979169270678331, 0, 1, 0, -0.049979169270678331, 0, 0.99875026039496628"
    left = ros.format("left", "plumb_bob", 5, "-0.1, 0.02, 0.001, 0, 0", rot, 0)
    right = ros.format("right", "equidistant", 4, "0.01, -0.002, 0, 0", "1, 0, 0, 0, 1, 0, 0, 0, 1", -60)
    (out / "ros-pair").write_bytes((left + "\0" + right).encode())   # a rig from R_i, P_i
    (out / "ros-mono").write_bytes((left + "\0" + left).encode())    # no baseline: refused
    # finding: a model name over two lines made a two-line message
    (out / "model-newline").write_bytes(b"%YAML:1.0\n---\ndistortion_model: \"plumb\\nbob\"\n")


def png_chunk(kind, data):
    return (struct.pack(">I", len(data)) + kind + data +
            struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff))


def png(w, h, color, depth, extra=b"", seed=1):
    rng = random.Random(seed)
    chans = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[color]
    row_bytes = (w * chans * depth + 7) // 8
    raw = b"".join(bytes([rng.randrange(5)]) + bytes(rng.randrange(256) for _ in range(row_bytes))
                   for _ in range(h))
    ihdr = struct.pack(">IIBBBBB", w, h, depth, color, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + extra +
            png_chunk(b"IDAT", zlib.compress(raw)) + png_chunk(b"IEND", b""))


def png_seeds(out):
    plte = png_chunk(b"PLTE", bytes(range(48)))
    (out / "gray8.png").write_bytes(png(7, 5, 0, 8))
    (out / "gray1.png").write_bytes(png(9, 3, 0, 1))
    (out / "gray16.png").write_bytes(png(4, 4, 0, 16))
    (out / "ga8.png").write_bytes(png(3, 6, 4, 8))
    (out / "rgb8.png").write_bytes(png(5, 5, 2, 8))
    (out / "rgb16.png").write_bytes(png(2, 3, 2, 16))
    (out / "rgba8.png").write_bytes(png(6, 2, 6, 8))
    (out / "pal4.png").write_bytes(png(8, 4, 3, 4, plte))
    (out / "pal8trns.png").write_bytes(png(4, 4, 3, 8, plte + png_chunk(b"tRNS", b"\x00\x80")))
    (out / "graytrns.png").write_bytes(png(4, 4, 0, 8, png_chunk(b"tRNS", b"\x00\x10")))


def jpeg_seeds(out, cli):
    if not cli:
        return
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        for name, data in (("gray", png(16, 8, 0, 8)), ("rgb", png(9, 17, 2, 8))):
            src = t / f"{name}.png"
            src.write_bytes(data)
            subprocess.run([cli, "warp", str(src), "-H", "1,0,0,0,1,0,0,0,1",
                            "-o", str(out / f"{name}.jpg")], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def main():
    args = sys.argv[1:]
    cli = None
    if "--epirect" in args:
        i = args.index("--epirect")
        cli = args[i + 1]
        del args[i:i + 2]
    name, out = args[0], Path(args[1])
    out.mkdir(parents=True, exist_ok=True)
    if name == "remap":
        byte_seeds(out, name, 8, 120)
        remap_found_seeds(out)
    elif name == "fundamental":
        byte_seeds(out, name, 4, 300)
        fundamental_found_seeds(out)
    elif name == "rectify":
        byte_seeds(out, name, 6, 300)
    elif name == "matches":
        matches_seeds(out)
    elif name == "png":
        png_seeds(out)
    elif name == "calib":
        calib_seeds(out)
    elif name == "jpeg":
        jpeg_seeds(out, cli)
    elif name == "calib":
        calib_seeds(out)
    else:
        sys.exit(f"make-corpus.py: no seeds for '{name}'")


main()
