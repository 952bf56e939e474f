"""Switch off the EGL renderer plugin's shadow-map pass.

PyBullet's ``eglRenderer`` plugin renders every frame three times: a shadow map (a
4096 x 4096 16-bit depth texture: cleared, every instance drawn into it, mip-mapped), the
colour image, and the segmentation mask. On Mesa llvmpipe the shadow pass took about 40 %
of a 640x480 frame of the paddy field (measured with ``perf``: the rasterizer threads
spent most of it clearing that texture). Its shadows fall on the mud under turbid water,
where they do not show: colour images with and without it differ by about 1.2 grey levels
in the mean, and segmentation masks not at all.

PyBullet offers no switch for it: ``getCameraImage(shadow=...)`` does not reach this
renderer, and the pass is governed by a file-local global of the plugin's instancing
renderer, ``bool useShadowMap = true`` ("todo: make this configurable"). This module
finds that byte through the plugin file's ELF symbol table and the process's memory map
and clears it. Every check must pass (one object symbol of that name, one byte, in the
plugin's ``.data`` or ``.bss`` section, value 0 or 1, the plugin mapped in this process
and the byte's page mapped writable); otherwise nothing is written and the pass stays on.
Set ``PADDYSIM_EGL_SHADOW_PASS=1`` (:data:`OPT_OUT`) to leave the plugin untouched.
"""

from __future__ import annotations

import ctypes
import functools
import os
import struct

SYMBOL = b"useShadowMap"
OPT_OUT = "PADDYSIM_EGL_SHADOW_PASS"  # "1": keep the plugin's shadow pass, write nothing
_SHT_SYMTAB = 2
_STT_OBJECT = 1
_DATA_SECTIONS = (b".data", b".bss")


@functools.lru_cache(maxsize=4)
def _symbol(path: str, name: bytes) -> tuple[int, int] | None:
    """(address relative to the offset-0 mapping, size) of the ``name`` object symbol in
    the ELF64 little-endian file's .symtab; None unless there is exactly one and it lies
    inside a ``.data`` or ``.bss`` section (writable data, not code or constants)."""
    with open(path, "rb") as fh:
        data = fh.read()
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:  # ELF, 64-bit, little-endian
        return None
    phoff, = struct.unpack_from("<Q", data, 0x20)
    phentsize, phnum = struct.unpack_from("<HH", data, 0x36)
    first_vaddr = None  # p_vaddr of the PT_LOAD segment that maps file offset 0
    for i in range(phnum):
        p_type, _, p_offset, p_vaddr = struct.unpack_from("<IIQQ", data, phoff + i * phentsize)
        if p_type == 1 and p_offset == 0:
            first_vaddr = p_vaddr
    if first_vaddr is None:
        return None
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize)
                for i in range(shnum)]
    shstrndx, = struct.unpack_from("<H", data, 0x3E)
    names_at = sections[shstrndx][4]

    def section_name(index: int) -> bytes:
        start = names_at + sections[index][0]
        return data[start:data.index(b"\0", start)]

    found = []
    for sh_type, sh_offset, sh_size, sh_link, sh_entsize in (
            (s[1], s[4], s[5], s[6], s[9]) for s in sections):
        if sh_type != _SHT_SYMTAB or sh_entsize != 24:
            continue
        strtab_offset = sections[sh_link][4]
        for k in range(sh_size // 24):
            st_name, st_info, _, st_shndx, st_value, st_size = struct.unpack_from(
                "<IBBHQQ", data, sh_offset + k * 24)
            end = data.index(b"\0", strtab_offset + st_name)
            if data[strtab_offset + st_name:end] != name or st_info & 0xF != _STT_OBJECT:
                continue
            if not 0 < st_shndx < len(sections):  # undefined, absolute or common: refuse
                return None
            sec_addr, sec_size = sections[st_shndx][3], sections[st_shndx][5]
            if section_name(st_shndx) not in _DATA_SECTIONS or not (
                    sec_addr <= st_value and st_value + st_size <= sec_addr + sec_size):
                return None
            found.append((st_value - first_vaddr, st_size))
    return found[0] if len(found) == 1 else None


def _load_base(path: str) -> int | None:
    """Where the shared object at ``path`` is mapped in this process (offset-0 mapping)."""
    real = os.path.realpath(path)
    name = os.path.basename(real)
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            for line in fh:
                if name not in line:
                    continue
                fields = line.split()
                if len(fields) >= 6 and fields[2] == "00000000" and \
                        os.path.realpath(fields[5]) == real:
                    return int(fields[0].split("-")[0], 16)
    except OSError:
        return None
    return None


def _writable(address: int) -> bool:
    """Whether ``address`` lies in a mapping of this process that is readable and writable."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            for line in fh:
                fields = line.split()
                lo, hi = (int(x, 16) for x in fields[0].split("-"))
                if lo <= address < hi:
                    return fields[1].startswith("rw")
    except (OSError, ValueError, IndexError):
        return False
    return False


def set_shadow_pass(plugin_path: str, enabled: bool) -> bool:
    """Set the loaded plugin's ``useShadowMap`` flag; True when it now reads ``enabled``.
    Writes nothing (returns False) when ``PADDYSIM_EGL_SHADOW_PASS=1`` or any check fails.
    Switching the pass on in a running process needs fresh sessions (the default; not
    ``PADDYSIM_REUSE_EGL=1``, see :mod:`paddysim.world.bullet`): on a kept, emptied
    session that pass crashed the renderer."""
    if os.environ.get(OPT_OUT, "").strip() == "1":
        return False
    try:
        sym = _symbol(plugin_path, SYMBOL)
    except (OSError, struct.error, ValueError, IndexError):
        return False
    base = _load_base(plugin_path)
    if sym is None or base is None or sym[1] != 1 or not _writable(base + sym[0]):
        return False
    flag = ctypes.c_uint8.from_address(base + sym[0])
    if flag.value not in (0, 1):  # not a bool: not the byte we think it is
        return False
    flag.value = int(enabled)
    return True


def disable_shadow_pass(plugin_path: str) -> bool:
    """Switch the pass off; True when it is off now."""
    return set_shadow_pass(plugin_path, False)
