"""Reading a URDF of many fixed links: our reader (``RobotSpec.from_urdf``, links merged into
rigid bodies) against Pinocchio building its model of the same text, in the same run; the
reader must be linear in the links (four times the links, about four times the time).
"""

from __future__ import annotations

from benchmarks._timing import median_time

SIZES = (2000, 8000, 20000)


def many_fixed_links(n: int) -> str:
    """A body with ``n`` small links welded on in a binary tree, and one tail."""
    inertia = 'ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"'
    links = [f'<link name="l{i}"><inertial><mass value="0.01"/><inertia {inertia}/></inertial></link>'
             for i in range(n)]
    joints = [f'<joint name="j{i}" type="fixed"><parent link="l{(i - 1) // 2}"/><child link="l{i}"/>'
              '<origin xyz="0.01 0 0"/></joint>' for i in range(1, n)]
    tail = (f'<link name="tail"><inertial><mass value="0.1"/><inertia {inertia}/></inertial></link>'
            '<joint name="swing" type="revolute"><parent link="l0"/><child link="tail"/>'
            '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="10"/></joint>')
    return f'<robot name="many">{"".join(links)}{"".join(joints)}{tail}</robot>'


def main() -> None:
    import pinocchio as pin

    from reorient.robot import RobotSpec

    ours, theirs = {}, {}
    for n in SIZES:
        text = many_fixed_links(n)
        ours[n] = median_time(lambda t=text: RobotSpec.from_urdf(t, appendages=["swing"]), repeats=3)
        theirs[n] = median_time(lambda t=text: pin.buildModelFromXML(t), repeats=3)
        print(f"{n:6d} fixed links: RobotSpec.from_urdf {ours[n]:.2f} s | Pinocchio buildModelFromXML "
              f"{theirs[n]:.2f} s = {theirs[n] / ours[n]:.2f}x ours")
    a, b = SIZES[0], SIZES[1]
    print(f"x{b // a} links: ours x{ours[b] / ours[a]:.2f} (linear: x{b // a}), Pinocchio "
          f"x{theirs[b] / theirs[a]:.2f}; target: 20,000 links in under 5 s ({ours[SIZES[-1]]:.2f} s)")
