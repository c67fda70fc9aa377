// A reader header of the fixture.
#pragma once
