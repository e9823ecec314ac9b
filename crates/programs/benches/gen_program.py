#!/usr/bin/env python3
"""Writes a large robot program for the end-to-end memory and time measurements of
docs/performance.md ("Memory per motion").

    python3 crates/programs/benches/gen_program.py --dialect rapid --motions 100000 --out DIR

Each program is N linear motions 0.1 mm apart on a zig-zag (rows of 1,000 motions, 0.1 mm
between rows), in reach of the robot named below, with the tool pointing down; one sample
per motion when checked. Lengths in mm and angles in degrees unless the dialect prints metres
and radians (URScript). The files are written into DIR (created if missing) and the path of
the program to pass as `--program` is printed.

- urscript: `big.script`, a `movej` home then `movel(p[..])` in the robot base frame (m, rad);
  robot `ur5e`.
- krl: `big.src` + `big.dat`, a `PTP` home then `LIN` motions; every other one to an inline
  frame, the others to a named `E6POS` of the `.dat`, in `BASE_DATA[1]` (`$BASE` set in the
  `.src`); robot `kr6_r900`.
- rapid: `big.mod`, a `robtarget` declaration per motion, the motions in `main`, all in one
  `wobjdata`; robot `irb120`.
- fanuc: `big.ls`, a `P[n]` per motion in user frame 0 (the robot base); robot `lrmate200id`.
- inform: `big.jbi`, a `Cnnnnn` base-frame position per motion.
"""

import argparse
import os
import sys


def zigzag(i):
    """Offset (mm) of motion i: x runs back and forth over 100 mm, y steps 0.1 mm a row."""
    j = i % 2000
    x = (j if j < 1000 else 1999 - j) * 0.1
    y = (i // 1000) * 0.1
    return x, y


def urscript(n, out):
    lines = ["def big():\n", "  movej([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0], a=1.2, v=0.5)\n"]
    for i in range(n):
        x, y = zigzag(i)
        lines.append(
            f"  movel(p[{0.4 + x * 1e-3:.6f}, {-0.1 + y * 1e-3:.6f}, 0.300000, 0.000000, 3.141593, 0.000000], a=1.2, v=0.25)\n"
        )
    lines.append("end\n")
    return write(out, "big.script", lines)


def krl(n, out):
    src = [
        "&ACCESS RVP\r\n",
        "DEF big( )\r\n",
        "$BASE = {X 400.0, Y -50.0, Z 300.0, A 0.0, B 0.0, C 0.0}\r\n",
        "PTP {A1 0.0, A2 -90.0, A3 90.0, A4 0.0, A5 45.0, A6 0.0}\r\n",
    ]
    dat = ["DEFDAT big\r\n"]
    for i in range(n):
        x, y = zigzag(i)
        if i % 2 == 0:
            src.append(f"LIN {{X {x:.3f}, Y {y:.3f}, Z 0.0, A 0.0, B 90.0, C 0.0}} C_DIS\r\n")
        else:
            src.append(f"LIN XP{i} C_DIS\r\n")
            dat.append(
                f"DECL E6POS XP{i}={{X {x:.3f},Y {y:.3f},Z 0.0,A 0.0,B 90.0,C 0.0,S 2,T 35,E1 0.0}}\r\n"
            )
    src.append("END\r\n")
    dat.append("ENDDAT\r\n")
    write(out, "big.dat", dat)
    return write(out, "big.src", src)


def rapid(n, out):
    lines = [
        "MODULE Big\n",
        '  PERS wobjdata wob:=[FALSE,TRUE,"",[[300,-50,300],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];\n',
    ]
    for i in range(n):
        x, y = zigzag(i)
        lines.append(
            f"  CONST robtarget p{i}:=[[{x:.3f},{y:.3f},0.000],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];\n"
        )
    lines.append("  PROC main()\n")
    for i in range(n):
        lines.append(f"    MoveL p{i},v500,z1,tool0\\WObj:=wob;\n")
    lines.append("  ENDPROC\nENDMODULE\n")
    return write(out, "big.mod", lines)


def fanuc(n, out):
    lines = ["/PROG  BIG\n", "/ATTR\n", "/MN\n", "   1:  UFRAME_NUM=0 ;\n", "   2:  UTOOL_NUM=0 ;\n"]
    for i in range(n):
        lines.append(f"{i + 3:6}:L P[{i + 1}] 500mm/sec CNT50    ;\n")
    lines.append("/POS\n")
    for i in range(n):
        x, y = zigzag(i)
        lines.append(
            f"P[{i + 1}]{{\n   GP1:\n\tUF : 0, UT : 0,\t\tCONFIG : 'N U T, 0, 0, 0',\n"
            f"\tX = {400 + x:12.3f} mm,\tY = {-50 + y:12.3f} mm,\tZ = {300:12.3f} mm,\n"
            f"\tW = {180:12.3f} deg,\tP = {0:12.3f} deg,\tR = {0:12.3f} deg\n}};\n"
        )
    lines.append("/END\n")
    return write(out, "big.ls", lines)


def inform(n, out):
    lines = [
        "/JOB\r\n",
        "//NAME BIG\r\n",
        "//POS\r\n",
        f"///NPOS {n},0,0,0,0,0\r\n",
        "///TOOL 0\r\n",
        "///POSTYPE BASE\r\n",
        "///RECTAN\r\n",
        "///RCONF 0,0,0,0,0,0,0,0\r\n",
    ]
    for i in range(n):
        x, y = zigzag(i)
        lines.append(f"C{i:05}={400 + x:.3f},{-50 + y:.3f},300.000,180.00,0.00,0.00\r\n")
    lines += ["//INST\r\n", "///DATE 2026/04/02 10:00\r\n", "///ATTR SC,RW,RJ\r\n", "///GROUP1 RB1\r\n", "NOP\r\n"]
    for i in range(n):
        lines.append(f"MOVL C{i:05} V=100.0\r\n")
    lines.append("END\r\n")
    return write(out, "big.jbi", lines)


def write(out, name, lines):
    path = os.path.join(out, name)
    with open(path, "w", newline="") as f:
        f.writelines(lines)
    return path


DIALECTS = {"urscript": urscript, "krl": krl, "rapid": rapid, "fanuc": fanuc, "inform": inform}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dialect", choices=sorted(DIALECTS), required=True)
    p.add_argument("--motions", type=int, default=100_000)
    p.add_argument("--out", required=True, help="directory to write into")
    a = p.parse_args()
    if a.dialect == "inform" and a.motions > 100_000:
        sys.exit("inform: position names C00000..C99999 allow at most 100,000 motions")
    os.makedirs(a.out, exist_ok=True)
    print(DIALECTS[a.dialect](a.motions, a.out))


if __name__ == "__main__":
    main()
