"""`python -m acw.dialect.doc`: the message reference of docs/protocol.md, from acw.xml.

The tables between the `<!-- messages:begin -->` and `<!-- messages:end -->` markers of
docs/protocol.md are this output; a test keeps them in sync with the XML.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET

from acw.dialect import XML_PATH


def _clean(text: str | None) -> str:
    return " ".join((text or "").split()).replace("|", "\\|")


def render() -> str:
    root = ET.parse(XML_PATH).getroot()
    out: list[str] = []
    for m in root.iter("message"):
        out.append(f"#### {m.get('id')} `{m.get('name')}`\n")
        out.append(_clean(m.findtext("description")) + "\n")
        out.append("| field | type | meaning |")
        out.append("|---|---|---|")
        for f in m.iter("field"):
            extra = []
            if f.get("enum"):
                extra.append(f"enum `{f.get('enum')}`")
            if units := f.get("units"):
                extra.append(units)
            suffix = f" ({', '.join(extra)})" if extra else ""
            out.append(f"| `{f.get('name')}` | `{f.get('type')}` | {_clean(f.text)}{suffix} |")
        out.append("")
    out.append("#### Enums\n")
    for e in root.iter("enum"):
        entries = ", ".join(f"{x.get('value')} `{x.attrib['name'].removeprefix(e.attrib['name'] + '_')}`" for x in e.iter("entry"))
        out.append(f"- `{e.get('name')}`: {entries}")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.stdout.write(render())
