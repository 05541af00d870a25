"""Characters held out of every corpus, benchmark, test and tuning set of the project.

robodraw's figures are re-measured elsewhere on line drawings of characters that no part of
the project has seen. The list of those characters is kept here only as SHA-256 digests (the
first 10 hex digits of each character's UTF-8 bytes), so that the characters themselves never
appear in the repository; :func:`check_unreserved` refuses any of them, and every corpus of
``planners`` (and the stroke benchmark) passes its characters through it.
"""

from __future__ import annotations

import hashlib

_RESERVED_SHA256_10 = frozenset({
    "02790f9a0d", "0526b4cbc6", "07fd5f1ecb", "0a2a37d948", "0c46ca1604", "0d554779d0", "0ede0734dd",
    "10d843ac6c", "1197bec9a1", "140ede2642", "1509bffc0b", "16f57b4e6a", "185d7067a6", "18e633f778",
    "1900fc900e", "1bec130e29", "1c6a2e35b1", "1d67795a2e", "1d9c1b82db", "1fcfdc11eb", "202dde3b9b",
    "2294d48283", "2651a15cd9", "2758ca1e90", "278b89a0cc", "294b596ce9", "2c21e2cbf5", "2d1a0d38a1",
    "315935fd51", "3418bb61ac", "370a7e104c", "377589b2e9", "393a4be0ef", "3aff764bf3", "3bfb6f9456",
    "3ce5765fbe", "3e6d73461f", "4340adaf23", "47ed0cc976", "48005f079c", "4834c87e2e", "49300493b1",
    "4f61f00de5", "500cc26a2b", "5057578246", "5095d73027", "51554f61c3", "51ad0a8715", "551ae52d5c",
    "5618dc0903", "56c6244880", "57130238e4", "58f7764311", "59982b9ebf", "5a8d708238", "5b43c02074",
    "5ba559b977", "5c616a3d67", "5c8437e96f", "5c98cf3b2e", "5ca4267687", "5d1fbf4ce8", "5dc2c8c66e",
    "60bf183833", "6782f34b65", "68e5adc441", "6b069d7472", "6bd48039e0", "6e222c1aa0", "6e46b0c7e4",
    "6e5d43f7c9", "6f8ed7c440", "70fc1eb27b", "7441709274", "76d6ed70ac", "77d1fbd9a8", "78667273b1",
    "790e7ba7d0", "7acbb908cf", "7baeb1c107", "7bd46c8d4b", "7d5b6e7c1a", "7d6f285975", "7e756831b6",
    "7eccd1115f", "8231239fbc", "828ca62576", "849ff4193a", "85747d1990", "87c9a2c2e7", "89b1f7db82",
    "8cbb166f8a", "8e20e2a22b", "8f545643f2", "96e6a64f35", "9abaf17431", "9c7f68fd7a", "9ca8c094c8",
    "9dcdc2b289", "a122901435", "a467c4925e", "a6ebcfc1e2", "a715360bed", "a7685f199e", "a7d8c5314e",
    "a97f34d99e", "aa44829193", "ac63f68657", "acb0a7bf45", "aead773aec", "af3bd6e957", "b0e2a8e00f",
    "b6cf95533f", "b82e2bfe04", "b87a5fd771", "b8d9430990", "b8feccc658", "bb961ed034", "c05a8ae32e",
    "c109be72dc", "c377df8262", "c3c30c7041", "c7ae0f0304", "cbb20d5c95", "cd07ff1eaa", "cd44dff084",
    "ce1b850700", "ce32a6ca87", "ce59819f5f", "cf0e9dac52", "d154b0da3f", "d1e45402fb", "d6073c9183",
    "d61b587106", "d7be87a77f", "dbae348ecd", "dc06d9119c", "de7a3bd3fd", "e0ced63a5c", "e1384c67d9",
    "e2436b3f80", "e24d9576a7", "e331d61755", "e59bb19d07", "e5a523a937", "e65c0caac2", "e8ef4963ef",
    "eb6f9b40e2", "eea50f4175", "eec61b5bdb", "f17ede1f7a", "f1d9eb390e", "f368efc3f7", "f4c05d2441",
    "f5603bfcc2", "f5ae497167", "f778956928", "f7c472d311", "f8b0481e32", "f9d6b09e47", "fa7c8b0913",
    "fc1a6dc7ac", "fc4615977c", "fdd2819796", "ffd989e75a",
})


def is_reserved(char: str) -> bool:
    """Whether ``char`` (one character) is one of the held-out characters."""
    return hashlib.sha256(char.encode("utf-8")).hexdigest()[:10] in _RESERVED_SHA256_10


def check_unreserved(chars: str, where: str) -> str:
    """``chars`` unchanged, or a ValueError naming ``where`` and the held-out characters in it."""
    bad = [c for c in dict.fromkeys(chars) if is_reserved(c)]
    if bad:
        raise ValueError(f"{where}: {len(bad)} held-out character(s) (planners.reserved) "
                         f"may not be used: {''.join(bad)}")
    return chars
